// YAML -> Trajectory (see makeTrajectory in trajectory.hpp for the keys).
#include "pf_tracker/core/sim/trajectory.hpp"

#include <set>
#include <stdexcept>

namespace pf_tracker {
namespace {

class Reader {
 public:
  Reader(const YAML::Node& n, std::string type, std::set<std::string> allowed) : n_(n), type_(std::move(type)) {
    allowed.insert("type");
    for (const auto& kv : n_) {
      if (!kv.first.IsScalar()) fail("?", "keys must be plain names");
      const std::string key = kv.first.as<std::string>();
      if (!allowed.count(key)) fail(key, "unknown key");
    }
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument("trajectory " + type_ + "." + key + ": " + what);
  }
  template <typename T>
  T get(const std::string& key, const T& fallback) const {
    if (!n_[key]) return fallback;
    try {
      return n_[key].as<T>();
    } catch (const YAML::Exception& e) {
      fail(key, e.what());
    }
  }
  template <typename T>
  T need(const std::string& key) const {
    if (!n_[key]) fail(key, "missing");
    return get<T>(key, T());
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback, bool required = false) const {
    if (!n_[key]) {
      if (required) fail(key, "missing");
      return fallback;
    }
    const auto v = get<std::vector<double>>(key, {});
    if (v.size() != 3) fail(key, "expected [x, y, z]");
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Vector2d vec2(const std::string& key, const Eigen::Vector2d& fallback) const {
    if (!n_[key]) return fallback;
    const auto v = get<std::vector<double>>(key, {});
    if (v.size() != 2) fail(key, "expected [x, y]");
    return Eigen::Vector2d(v[0], v[1]);
  }

 private:
  YAML::Node n_;
  std::string type_;
};

}  // namespace

std::unique_ptr<Trajectory> makeTrajectory(const YAML::Node& node) {
  if (!node || !node.IsMap() || !node["type"]) {
    throw std::invalid_argument("trajectory: expected a map with a 'type' key");
  }
  const std::string type = node["type"].as<std::string>();
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  if (type == "static") {
    Reader r(node, type, {"position", "yaw"});
    return std::make_unique<StaticTrajectory>(r.vec3("position", origin, true), r.get<double>("yaw", 0.0));
  }
  if (type == "waypoints") {
    Reader r(node, type, {"points", "speed", "dwell", "loop"});
    const auto raw = r.need<std::vector<std::vector<double>>>("points");
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : raw) {
      if (p.size() != 3) r.fail("points", "each point must be [x, y, z]");
      pts.emplace_back(p[0], p[1], p[2]);
    }
    return std::make_unique<WaypointTrajectory>(pts, r.get<double>("speed", 0.5), r.get<double>("dwell", 0.0),
                                                r.get<bool>("loop", true));
  }
  if (type == "rectangle") {
    Reader r(node, type, {"center", "size", "speed", "dwell"});
    const Eigen::Vector2d size = r.vec2("size", Eigen::Vector2d(3.0, 2.0));
    return makeRectangle(r.vec3("center", origin), size.x(), size.y(), r.get<double>("speed", 0.4),
                         r.get<double>("dwell", 0.0));
  }
  if (type == "circle") {
    Reader r(node, type, {"center", "radius", "speed", "clockwise", "phase"});
    return std::make_unique<CircleTrajectory>(r.vec3("center", origin), r.get<double>("radius", 1.0),
                                              r.get<double>("speed", 0.5), r.get<bool>("clockwise", false),
                                              r.get<double>("phase", 0.0));
  }
  if (type == "figure_eight") {
    Reader r(node, type, {"center", "half_size", "period"});
    const Eigen::Vector2d h = r.vec2("half_size", Eigen::Vector2d(1.5, 0.75));
    return std::make_unique<FigureEightTrajectory>(r.vec3("center", origin), h.x(), h.y(),
                                                   r.get<double>("period", 20.0));
  }
  if (type == "walking_person") {
    Reader r(node, type,
             {"start", "heading", "area_min", "area_max", "speed_min", "speed_max", "accel_max", "stop_decel",
              "turn_rate_max", "turn_noise", "speed_change_rate", "pause_rate", "stop_rate", "pause_min",
              "pause_max", "seed"});
    WalkingPersonConfig c;
    c.start_W = r.vec3("start", c.start_W);
    c.start_heading_rad = r.get<double>("heading", c.start_heading_rad);
    c.area_min_W = r.vec2("area_min", c.area_min_W);
    c.area_max_W = r.vec2("area_max", c.area_max_W);
    c.speed_min_mps = r.get<double>("speed_min", c.speed_min_mps);
    c.speed_max_mps = r.get<double>("speed_max", c.speed_max_mps);
    c.accel_max_mps2 = r.get<double>("accel_max", c.accel_max_mps2);
    c.stop_decel_mps2 = r.get<double>("stop_decel", c.stop_decel_mps2);
    c.turn_rate_max_radps = r.get<double>("turn_rate_max", c.turn_rate_max_radps);
    c.turn_noise = r.get<double>("turn_noise", c.turn_noise);
    c.speed_change_rate_hz = r.get<double>("speed_change_rate", c.speed_change_rate_hz);
    c.pause_rate_hz = r.get<double>("pause_rate", c.pause_rate_hz);
    c.stop_rate_hz = r.get<double>("stop_rate", c.stop_rate_hz);
    c.pause_min_s = r.get<double>("pause_min", c.pause_min_s);
    c.pause_max_s = r.get<double>("pause_max", c.pause_max_s);
    c.seed = r.get<std::uint32_t>("seed", c.seed);
    return std::make_unique<WalkingPersonTrajectory>(c);
  }
  throw std::invalid_argument("trajectory: unknown type '" + type +
                              "' (static, waypoints, rectangle, circle, figure_eight, walking_person)");
}

}  // namespace pf_tracker
