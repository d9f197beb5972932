#include "pf_tracker/core/mocap/body_config.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <set>
#include <stdexcept>

namespace pf_tracker {
namespace {

bool isIdentifier(const std::string& s) {
  if (s.empty()) return false;
  auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(s[0])) return false;
  for (char c : s) {
    if (!alpha(c) && !(c >= '0' && c <= '9')) return false;
  }
  return true;
}

const std::set<std::string>& knownKeys() {
  static const std::set<std::string> keys = {"name", "frame", "role", "shape", "dimensions", "pose_topic",
                                             "trajectory"};
  return keys;
}

}  // namespace

BodyRole parseBodyRole(const std::string& s) {
  if (s == "drone") return BodyRole::kDrone;
  if (s == "target") return BodyRole::kTarget;
  if (s == "obstacle") return BodyRole::kObstacle;
  throw std::invalid_argument("role must be drone, target or obstacle, got '" + s + "'");
}

const char* toString(BodyRole r) {
  switch (r) {
    case BodyRole::kDrone: return "drone";
    case BodyRole::kTarget: return "target";
    case BodyRole::kObstacle: return "obstacle";
  }
  return "unknown";
}

void BodyConfig::validate() const {
  const std::string where = "body '" + name + "': ";
  if (!isIdentifier(name)) throw std::invalid_argument(where + "name must match [A-Za-z_][A-Za-z0-9_]*");
  if (frame.empty()) throw std::invalid_argument(where + "frame must not be empty");
  std::size_t n = 0;
  if (shape.empty()) {
    n = 0;
  } else if (shape == "sphere") {
    n = 1;
  } else if (shape == "box") {
    n = 3;
  } else if (shape == "cylinder") {
    n = 2;
  } else {
    throw std::invalid_argument(where + "shape must be sphere, box or cylinder, got '" + shape + "'");
  }
  if (role == BodyRole::kObstacle && shape.empty()) {
    throw std::invalid_argument(where + "an obstacle needs a shape (sphere, box or cylinder)");
  }
  if (dimensions.size() != n) {
    throw std::invalid_argument(where + "dimensions must have " + std::to_string(n) + " values for shape '" +
                                shape + "', got " + std::to_string(dimensions.size()));
  }
  for (std::size_t i = 0; i < dimensions.size(); ++i) {
    requirePositive(where + "dimensions[" + std::to_string(i) + "]", dimensions[i]);
  }
}

std::vector<BodyConfig> parseBodies(const YAML::Node& root) {
  if (!root.IsMap() || !root["bodies"] || !root["bodies"].IsSequence()) {
    throw std::invalid_argument("bodies configuration: expected a map with a 'bodies:' list");
  }
  std::vector<BodyConfig> bodies;
  std::set<std::string> names, frames;
  const YAML::Node list = root["bodies"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node n = list[i];
    const std::string where = "bodies[" + std::to_string(i) + "]";
    if (!n.IsMap()) throw std::invalid_argument(where + " must be a map");
    for (const auto& kv : n) {
      // a list or map used as a key (found by test/fuzz): yaml-cpp's as<string> would throw its own error
      if (!kv.first.IsScalar()) throw std::invalid_argument(where + ": keys must be plain names");
      const std::string key = kv.first.as<std::string>();
      if (!knownKeys().count(key)) throw std::invalid_argument(where + ": unknown key '" + key + "'");
    }
    if (!n["name"]) throw std::invalid_argument(where + ": missing 'name'");
    if (!n["role"]) throw std::invalid_argument(where + ": missing 'role'");
    BodyConfig b;
    try {
      b.name = n["name"].as<std::string>();
      b.frame = n["frame"] ? n["frame"].as<std::string>() : b.name;
      b.role = parseBodyRole(n["role"].as<std::string>());
      b.shape = n["shape"] ? n["shape"].as<std::string>() : "";
      if (n["dimensions"]) b.dimensions = n["dimensions"].as<std::vector<double>>();
      b.pose_topic = n["pose_topic"] ? n["pose_topic"].as<std::string>() : "";
      if (n["trajectory"]) b.trajectory = YAML::Clone(n["trajectory"]);
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(where + ": " + e.what());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
    b.validate();
    if (!names.insert(b.name).second) throw std::invalid_argument(where + ": duplicate name '" + b.name + "'");
    if (!frames.insert(b.frame).second) {
      throw std::invalid_argument(where + ": frame '" + b.frame + "' already used by another body");
    }
    bodies.push_back(b);
  }
  if (bodies.empty()) throw std::invalid_argument("bodies configuration: the 'bodies:' list is empty");
  return bodies;
}

std::vector<BodyConfig> loadBodiesFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("bodies file '" + path + "': " + e.what());
  }
  try {
    return parseBodies(root);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("bodies file '" + path + "': " + e.what());
  }
}

}  // namespace pf_tracker
