#include "pf_tracker/core/map/map_config.hpp"

#include "map_yaml.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {

namespace map_yaml {

double number(const YAML::Node& node, const std::string& field) {
  if (!node || !node.IsScalar()) throw std::invalid_argument(field + " must be a number");
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument(field + " must be a number, got '" + node.Scalar() + "'");
  }
  requireFinite(field, v);
  return v;
}

std::string text(const YAML::Node& node, const std::string& field) {
  if (!node || !node.IsScalar()) throw std::invalid_argument(field + " must be a string");
  return node.as<std::string>();
}

std::vector<double> numbers(const YAML::Node& node, const std::string& field, int count) {
  if (!node || !node.IsSequence()) throw std::invalid_argument(field + " must be a list of numbers");
  if (count >= 0 && static_cast<int>(node.size()) != count) {
    throw std::invalid_argument(field + " must have " + std::to_string(count) + " entries, got " +
                                std::to_string(node.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(number(node[i], field + "[" + std::to_string(i) + "]"));
  }
  return out;
}

Eigen::Vector3d vector3(const YAML::Node& node, const std::string& field) {
  const auto v = numbers(node, field, 3);
  return {v[0], v[1], v[2]};
}

Eigen::Isometry3d pose(const YAML::Node& node, const std::string& field) {
  if (!node) return Eigen::Isometry3d::Identity();
  if (!node.IsMap()) throw std::invalid_argument(field + " must be a map {xyz: [..], rpy: [..]}");
  const Eigen::Vector3d xyz = node["xyz"] ? vector3(node["xyz"], field + ".xyz") : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rpy = node["rpy"] ? vector3(node["rpy"], field + ".rpy") : Eigen::Vector3d::Zero();
  return poseFromXyzRpy(xyz, rpy);
}

YAML::Node parse(const std::string& yaml_text, const std::string& what) {
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(what + ": YAML syntax error: " + e.what());
  }
}

std::string readFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + what + " '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace map_yaml

Eigen::Isometry3d poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = xyz;
  return T;
}

Shape Shape::sphere(double radius_m) { return Shape{Type::Sphere, {radius_m, 0.0, 0.0}}; }
Shape Shape::box(double x_m, double y_m, double z_m) { return Shape{Type::Box, {x_m, y_m, z_m}}; }
Shape Shape::cylinder(double radius_m, double height_m) {
  return Shape{Type::Cylinder, {radius_m, height_m, 0.0}};
}

Shape Shape::fromName(const std::string& name, const std::vector<double>& d, const std::string& field) {
  auto need = [&](std::size_t n) {
    if (d.size() != n) {
      throw std::invalid_argument(field + ": a " + name + " needs " + std::to_string(n) +
                                  " dimensions, got " + std::to_string(d.size()));
    }
  };
  Shape s;
  if (name == "sphere") {
    need(1);
    s = sphere(d[0]);
  } else if (name == "box") {
    need(3);
    s = box(d[0], d[1], d[2]);
  } else if (name == "cylinder") {
    need(2);
    s = cylinder(d[0], d[1]);
  } else {
    throw std::invalid_argument(field + " must be sphere, box or cylinder, got '" + name + "'");
  }
  s.validate(field);
  return s;
}

double Shape::boundingRadius() const {
  switch (type) {
    case Type::Sphere: return size.x();
    case Type::Box: return 0.5 * size.norm();
    case Type::Cylinder: return std::hypot(size.x(), 0.5 * size.y());
  }
  return 0.0;
}

std::string Shape::typeName() const {
  switch (type) {
    case Type::Sphere: return "sphere";
    case Type::Box: return "box";
    case Type::Cylinder: return "cylinder";
  }
  return "?";
}

void Shape::validate(const std::string& field) const {
  switch (type) {
    case Type::Sphere: requirePositive(field + ".radius", size.x()); break;
    case Type::Box:
      requirePositive(field + ".x", size.x());
      requirePositive(field + ".y", size.y());
      requirePositive(field + ".z", size.z());
      break;
    case Type::Cylinder:
      requirePositive(field + ".radius", size.x());
      requirePositive(field + ".height", size.y());
      break;
  }
}

void PrimitiveObstacle::validate() const {
  const std::string f = "primitive '" + id + "'";
  if (id.empty()) throw std::invalid_argument("primitive id must not be empty");
  shape.validate(f + ".shape");
  requireFinite(f + ".position", Eigen::Vector3d(T_W_O.translation()));
  if (!T_W_O.linear().allFinite()) throw std::invalid_argument(f + ".orientation must be finite");
  requireFinite(f + ".velocity", velocity_W);
}

void MapQueryConfig::validate() const {
  requirePositive("query.max_range_m", max_range_m);
  requireInRange("query.field_padding_m", field_padding_m, 0.0, 100.0);
  requireInRange("query.separation_angle_deg", separation_angle_deg, 0.0, 180.0);
  requireInRange("query.max_obstacles", max_obstacles, 1, 1000);
}

void MapConfig::validate() const {
  query.validate();
  for (std::size_t i = 0; i < octomaps.size(); ++i) {
    if (octomaps[i].file.empty()) {
      throw std::invalid_argument("octomaps[" + std::to_string(i) + "].file must not be empty");
    }
  }
  for (const auto& p : primitives) p.validate();
}

namespace {

MapConfig parseMapConfigNode(const YAML::Node& root, const std::string& base_dir) {
  MapConfig cfg;
  if (root && !root.IsNull() && !root.IsMap()) throw std::invalid_argument("map config must be a mapping (keys octomaps, primitives, ...)");
  if (root["octomaps"]) {
    const YAML::Node maps = root["octomaps"];
    if (!maps.IsSequence()) throw std::invalid_argument("octomaps must be a list");
    for (std::size_t i = 0; i < maps.size(); ++i) {
      const std::string f = "octomaps[" + std::to_string(i) + "]";
      OctomapSource src;
      src.file = map_yaml::text(maps[i]["file"], f + ".file");
      if (!src.file.empty() && src.file[0] != '/' && !base_dir.empty()) src.file = base_dir + "/" + src.file;
      if (maps[i]["name"]) {
        src.name = map_yaml::text(maps[i]["name"], f + ".name");
      } else {
        const auto slash = src.file.find_last_of('/');
        const std::string base = src.file.substr(slash == std::string::npos ? 0 : slash + 1);
        src.name = base.substr(0, base.find_last_of('.'));
      }
      src.T_W_M = map_yaml::pose(maps[i]["pose"], f + ".pose");
      cfg.octomaps.push_back(src);
    }
  }
  if (root["primitives"]) {
    const YAML::Node prims = root["primitives"];
    if (!prims.IsSequence()) throw std::invalid_argument("primitives must be a list");
    for (std::size_t i = 0; i < prims.size(); ++i) {
      const std::string f = "primitives[" + std::to_string(i) + "]";
      PrimitiveObstacle p;
      p.id = map_yaml::text(prims[i]["id"], f + ".id");
      p.shape = Shape::fromName(map_yaml::text(prims[i]["shape"], f + ".shape"),
                                map_yaml::numbers(prims[i]["dimensions"], f + ".dimensions", -1),
                                f + ".shape");
      p.T_W_O = map_yaml::pose(prims[i]["pose"], f + ".pose");
      if (prims[i]["velocity"]) p.velocity_W = map_yaml::vector3(prims[i]["velocity"], f + ".velocity");
      cfg.primitives.push_back(p);
    }
  }
  if (const YAML::Node q = root["query"]) {
    if (q["max_range_m"]) cfg.query.max_range_m = map_yaml::number(q["max_range_m"], "query.max_range_m");
    if (q["field_padding_m"]) cfg.query.field_padding_m = map_yaml::number(q["field_padding_m"], "query.field_padding_m");
    if (q["separation_angle_deg"]) {
      cfg.query.separation_angle_deg = map_yaml::number(q["separation_angle_deg"], "query.separation_angle_deg");
    }
    if (q["max_obstacles"]) {
      cfg.query.max_obstacles = static_cast<int>(map_yaml::number(q["max_obstacles"], "query.max_obstacles"));
    }
  }
  cfg.validate();
  return cfg;
}

}  // namespace

MapConfig parseMapConfig(const std::string& yaml_text, const std::string& base_dir) {
  const YAML::Node root = map_yaml::parse(yaml_text, "map config");
  try {
    return parseMapConfigNode(root, base_dir);
  } catch (const YAML::Exception& e) {
    // a node of the wrong kind where a mapping or list was expected (found by test/fuzz)
    throw std::invalid_argument(std::string("map config: ") + e.what());
  }
}

MapConfig loadMapConfig(const std::string& yaml_file) {
  const std::string text = map_yaml::readFile(yaml_file, "map config file");
  const auto slash = yaml_file.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : yaml_file.substr(0, slash);
  try {
    return parseMapConfig(text, dir);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("map config '" + yaml_file + "': " + e.what());
  }
}

}  // namespace pf_tracker
