#include "pf_tracker/core/faults/mocap_faults.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace faults {

namespace {

struct TypeName {
  MocapFaultType type;
  const char* name;
};
constexpr TypeName kTypeNames[] = {
    {MocapFaultType::kOff, "off"},          {MocapFaultType::kStuck, "stuck"},
    {MocapFaultType::kGarbage, "garbage"},  {MocapFaultType::kJump, "jump"},
    {MocapFaultType::kAxisFlip, "axis_flip"}, {MocapFaultType::kYUp, "y_up"},
    {MocapFaultType::kSwap, "swap"},        {MocapFaultType::kSlow, "slow"},
    {MocapFaultType::kDelayed, "delayed"},  {MocapFaultType::kIntermittent, "intermittent"},
};

// ENU world seen by a Y-up mocap: a rotation of -90 deg about x maps (x, y, z) to (x, z, -y).
const Eigen::Quaterniond kYUpFromEnu(Eigen::AngleAxisd(-M_PI / 2.0, Eigen::Vector3d::UnitX()));

}  // namespace

MocapFaultType parseMocapFaultType(const std::string& text, const std::string& where) {
  for (const auto& t : kTypeNames) {
    if (text == t.name) return t.type;
  }
  throw std::invalid_argument(where + ": unknown mocap fault type '" + text +
                              "' (off, stuck, garbage, jump, axis_flip, y_up, swap, slow, delayed, intermittent)");
}

const char* toString(MocapFaultType type) {
  for (const auto& t : kTypeNames) {
    if (type == t.type) return t.name;
  }
  return "?";
}

void MocapFault::validate(const std::string& where) const {
  if (body.empty()) throw std::invalid_argument(where + ".body must name a body");
  requireNonNegative(where + ".start_s", start_s);
  if (std::isnan(end_s) || !(end_s > start_s)) {
    throw std::invalid_argument(where + ".end_s must be after start_s, got " + std::to_string(end_s));
  }
  switch (type) {
    case MocapFaultType::kJump: requireFinite(where + ".offset_m", offset_m); break;
    case MocapFaultType::kAxisFlip:
      if (axis != 'x' && axis != 'y' && axis != 'z') {
        throw std::invalid_argument(where + ".axis must be x, y or z, got '" + std::string(1, axis) + "'");
      }
      break;
    case MocapFaultType::kSwap:
      if (other_body.empty() || other_body == body) {
        throw std::invalid_argument(where + ".other_body must name another body");
      }
      break;
    case MocapFaultType::kSlow:
      if (keep_every < 2) throw std::invalid_argument(where + ".keep_every must be >= 2, got " + std::to_string(keep_every));
      break;
    case MocapFaultType::kDelayed: requirePositive(where + ".delay_s", delay_s); break;
    case MocapFaultType::kIntermittent:
      requirePositive(where + ".on_s", on_s);
      requirePositive(where + ".off_s", off_s);
      break;
    default: break;
  }
}

std::vector<MocapFault> parseMocapFaults(const std::string& yaml_text, const std::string& where) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(where + ": not valid YAML (" + e.what() + ")");
  }
  std::vector<MocapFault> out;
  if (!root || root.IsNull()) return out;
  if (!root.IsSequence()) throw std::invalid_argument(where + ": must be a list of faults");
  static const std::set<std::string> keys = {"body", "type", "start_s", "end_s", "offset_m", "axis",
                                             "other_body", "keep_every", "delay_s", "on_s", "off_s"};
  for (std::size_t i = 0; i < root.size(); ++i) {
    const YAML::Node n = root[i];
    const std::string name = where + "[" + std::to_string(i) + "]";
    if (!n.IsMap()) throw std::invalid_argument(name + " must be a mapping");
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) throw std::invalid_argument(name + ": keys must be plain names");
      if (!keys.count(kv.first.as<std::string>())) {
        throw std::invalid_argument(name + ": unknown key '" + kv.first.as<std::string>() + "'");
      }
    }
    if (!n["body"] || !n["type"]) throw std::invalid_argument(name + " needs body and type");
    try {
      MocapFault f;
      f.body = n["body"].as<std::string>();
      f.type = parseMocapFaultType(n["type"].as<std::string>(), name + ".type");
      if (n["start_s"]) f.start_s = n["start_s"].as<double>();
      if (n["end_s"]) f.end_s = n["end_s"].as<double>();
      if (n["offset_m"]) {
        const auto v = n["offset_m"].as<std::vector<double>>();
        if (v.size() != 3) throw std::invalid_argument(name + ".offset_m must have 3 numbers");
        f.offset_m = Eigen::Vector3d(v[0], v[1], v[2]);
      }
      if (n["axis"]) {
        const std::string a = n["axis"].as<std::string>();
        f.axis = a.size() == 1 ? a[0] : '?';
      }
      if (n["other_body"]) f.other_body = n["other_body"].as<std::string>();
      if (n["keep_every"]) f.keep_every = n["keep_every"].as<int>();
      if (n["delay_s"]) f.delay_s = n["delay_s"].as<double>();
      if (n["on_s"]) f.on_s = n["on_s"].as<double>();
      if (n["off_s"]) f.off_s = n["off_s"].as<double>();
      f.validate(name);
      out.push_back(f);
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(name + ": a value has the wrong type (" + e.what() + ")");
    }
  }
  return out;
}

MocapFaultInjector::MocapFaultInjector(std::vector<MocapFault> faults) : faults_(std::move(faults)) {
  for (std::size_t i = 0; i < faults_.size(); ++i) faults_[i].validate("faults[" + std::to_string(i) + "]");
}

void MocapFaultInjector::onFrame(double now_s, const std::vector<MocapSample>& frame) {
  for (const MocapSample& in : frame) {
    ++counters_.samples_in;
    MocapSample s = in;
    bool drop = false, altered = false;
    double release_s = now_s;
    for (std::size_t i = 0; i < faults_.size() && !drop; ++i) {
      const MocapFault& f = faults_[i];
      // Swap is decided on the incoming name, so that both bodies trade (not both become one).
      const bool mine = in.body == f.body || (f.type == MocapFaultType::kSwap && in.body == f.other_body);
      if (!mine) continue;
      if (!f.activeAt(now_s)) {
        stuck_pose_.erase(i);
        continue;
      }
      switch (f.type) {
        case MocapFaultType::kOff: drop = true; break;
        case MocapFaultType::kIntermittent:
          drop = std::fmod(now_s - f.start_s, f.on_s + f.off_s) >= f.on_s;
          break;
        case MocapFaultType::kSlow: drop = (slow_counter_[i]++ % static_cast<std::uint64_t>(f.keep_every)) != 0; break;
        case MocapFaultType::kStuck: {
          auto it = stuck_pose_.find(i);
          if (it == stuck_pose_.end()) it = stuck_pose_.emplace(i, s).first;
          s.position_W = it->second.position_W;
          s.orientation_W = it->second.orientation_W;
          altered = true;
          break;
        }
        case MocapFaultType::kGarbage:
          s.position_W = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
          altered = true;
          break;
        case MocapFaultType::kJump: s.position_W += f.offset_m; altered = true; break;
        case MocapFaultType::kAxisFlip: s.position_W[f.axis - 'x'] = -s.position_W[f.axis - 'x']; altered = true; break;
        case MocapFaultType::kYUp:
          s.position_W = kYUpFromEnu * s.position_W;
          s.orientation_W = kYUpFromEnu * s.orientation_W;
          altered = true;
          break;
        case MocapFaultType::kSwap: s.body = in.body == f.body ? f.other_body : f.body; altered = true; break;
        case MocapFaultType::kDelayed:
          release_s += f.delay_s;
          ++counters_.delayed;
          break;
      }
    }
    if (drop) {
      ++counters_.dropped;
      continue;
    }
    if (altered) ++counters_.altered;
    queue_.emplace(release_s, s);
  }
}

std::vector<std::vector<MocapSample>> MocapFaultInjector::popDue(double now_s) {
  std::vector<std::vector<MocapSample>> out;
  double group_release = -1.0;
  while (!queue_.empty() && queue_.begin()->first <= now_s) {
    if (out.empty() || queue_.begin()->first != group_release) {
      out.emplace_back();
      group_release = queue_.begin()->first;
    }
    out.back().push_back(queue_.begin()->second);
    queue_.erase(queue_.begin());
    ++counters_.samples_out;
  }
  return out;
}

}  // namespace faults
}  // namespace pf_tracker
