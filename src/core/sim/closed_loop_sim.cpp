#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include "pf_tracker/core/mocap/body_filter.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/control/ring_anchor.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace pf_tracker {

ObstacleSample sampleCylinder(const CylinderObstacle& obstacle, const Eigen::Vector3d& drone_position_W,
                              double hull_radius_m) {
  Eigen::Vector3d offset = drone_position_W - obstacle.center_W;
  offset.z() = 0.0;
  const double distance = offset.norm();
  if (distance < 1e-9) throw std::invalid_argument("drone_position_W is on the axis of obstacle " + obstacle.id);
  ObstacleSample s;
  s.id = obstacle.id;
  s.normal_W = offset / distance;
  s.clearance_m = distance - obstacle.radius_m - hull_radius_m;
  s.nearest_point_W = obstacle.center_W + obstacle.radius_m * s.normal_W;
  s.nearest_point_W.z() = drone_position_W.z();
  s.velocity_W = obstacle.velocity_W;
  return s;
}

void ClosedLoopConfig::validate() const {
  field.validate();
  mapping.validate();
  dynamics.validate();
  requireInRange("ClosedLoopConfig.command_latency_s", command_latency_s, 0.0, 1.0);
  requireInRange("ClosedLoopConfig.measurement_latency_s", measurement_latency_s, 0.0, 1.0);
  requirePositive("ClosedLoopConfig.control_rate_hz", control_rate_hz);
  requireNonNegative("ClosedLoopConfig.tilt_limit_min_gain", tilt_limit_min_gain);
  requireNonNegative("ClosedLoopConfig.tilt_limit_switch_s", tilt_limit_switch_s);
  requirePositive("ClosedLoopConfig.physics_dt_s", physics_dt_s);
  requireInRange("ClosedLoopConfig.physics_dt_s", physics_dt_s, 0.0, 0.01);
  requirePositive("ClosedLoopConfig.duration_s", duration_s);
  requireInRange("ClosedLoopConfig.hover_before_track_s", hover_before_track_s, 0.0, 60.0);
  maneuver.validate();
  requireInRange("ClosedLoopConfig.mocap_rate_hz", mocap_rate_hz, 1.0, 2000.0);
  requireInRange("ClosedLoopConfig.mocap_noise_m", mocap_noise_m, 0.0, 0.1);
  requireNonNegative("ClosedLoopConfig.hull_radius_m", hull_radius_m);
  requirePositive("ClosedLoopConfig.settle_band_m", settle_band_m);
  requireFinite("ClosedLoopConfig.target.position_W", target.position_W);
  requireFinite("ClosedLoopConfig.target.velocity_W", target.velocity_W);
  link.validate();
  requireInRange("ClosedLoopConfig.wind_gust_mps2", wind_gust_mps2, 0.0, 10.0);
  requirePositive("ClosedLoopConfig.wind_gust_time_constant_s", wind_gust_time_constant_s);
  if (tracking_from_s >= duration_s) throw std::invalid_argument("ClosedLoopConfig.tracking_from_s must be below duration_s");
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string name = "ClosedLoopConfig.obstacles[" + std::to_string(i) + "]";
    requireFinite(name + ".center_W", obstacles[i].center_W);
    requirePositive(name + ".radius_m", obstacles[i].radius_m);
    requireFinite(name + ".velocity_W", obstacles[i].velocity_W);
  }
}

ClosedLoopResult runClosedLoop(const ClosedLoopConfig& config) {
  config.validate();
  PotentialField field(config.field);
  // The identifier is told what the velocity went through: the mocap filter, or nothing (the truth).
  MappingConfig mapping = config.mapping;
  if (!config.mocap_filter) mapping.identifier.velocity_filter_jerk_psd = 0.0;
  CommandMapper mapper(mapping);
  DroneLimits limits = config.mapping.limits;
  DroneDynamics drone(config.dynamics, limits);
  double commands_resume_s = -std::numeric_limits<double>::infinity();  // auto_tilt_limit's firmware hover
  drone.reset(config.initial);
  drone.setHover();

  struct Pending {
    double apply_at_s;
    CommandFractions command;
  };
  std::deque<Pending> in_flight;  // the command latency
  std::deque<std::pair<double, DynamicsState>> history;  // seen states (true or filtered), for the measurement latency
  BodyFilter mocap;  // config.mocap_filter: the full stack's mocap filter
  std::mt19937 mocap_rng(config.mocap_seed);
  std::normal_distribution<double> mocap_normal(0.0, 1.0);
  std::deque<std::pair<double, TargetState>> target_history;  // true target, for the measurement latency
  LinkImpairments link(config.link);
  std::mt19937 wind_rng(config.wind_seed);
  Eigen::Vector3d wind_W = Eigen::Vector3d::Zero();
  double last_apply_s = -std::numeric_limits<double>::infinity();  // commands keep their order under jitter (t < 0 in the hover)
  const double tracking_from_s = config.tracking_from_s >= 0.0 ? config.tracking_from_s : 0.5 * config.duration_s;
  double yaw_sq_sum = 0.0;
  bool have_last_target = false;
  Eigen::Vector3d last_target_W = Eigen::Vector3d::Zero();

  ClosedLoopResult result;
  const double inf = std::numeric_limits<double>::infinity();
  result.min_clearance_m = inf;
  result.closest_approach_m = inf;
  const double r_s = config.field.standoff_radius_m;
  const double control_period = 1.0 / config.control_rate_hz;
  const long steps = static_cast<long>(std::ceil(config.duration_s / config.physics_dt_s));
  // HOVER before TRACK (t < 0): the field holds the start, the mapping (trim observer, identifier) runs.
  const long hover_steps = static_cast<long>(std::ceil(config.hover_before_track_s / config.physics_dt_s));
  const Eigen::Vector3d hold_point_W = config.initial.position_W;
  IdentificationManeuver maneuver(config.maneuver);
  if (config.identification_maneuver && hover_steps > 0) maneuver.start(-hover_steps * config.physics_dt_s);
  const double hold_yaw_rad = config.initial.yaw_rad;
  double next_control_s = -hover_steps * config.physics_dt_s;
  Eigen::Vector3d last_field_goal_W = Eigen::Vector3d::Zero();  // the field's goal of the last step
  bool have_field_goal = false;
  double next_mocap_s = next_control_s;
  double last_outside_band_s = 0.0;
  bool ever_outside = false;
  double tracking_sq_sum = 0.0;
  long tracking_count = 0;
  double final_band_error = 0.0;
  // The preferred bearing on the ring, as ControllerCore keeps it (TRACK from t = 0).
  RingAnchor anchor;
  bool have_bearing_start = false;
  double bearing_start = 0.0, bearing_now = 0.0;
  bool last_within = false;

  for (long k = -hover_steps; k <= steps; ++k) {
    const double t = k * config.physics_dt_s;
    const bool hovering = k < 0;  // nothing is judged before TRACK
    const double t_target = std::max(0.0, t);  // the target waits at its t = 0 pose meanwhile
    const DynamicsState& s = drone.state();
    TargetState target_now = config.target;
    if (config.target_trajectory) {
      const TrajectorySample ts = config.target_trajectory->sample(t_target);
      target_now.position_W = ts.position_W;
      target_now.velocity_W = ts.velocity_W;
    } else {
      target_now.position_W = config.target.position_W + config.target.velocity_W * t_target;
    }
    const Eigen::Vector3d& target_now_W = target_now.position_W;
    if (have_last_target && !hovering) result.target_path_m += (target_now_W - last_target_W).norm();
    last_target_W = target_now_W;
    have_last_target = true;
    const double target_distance = (s.position_W - target_now_W).head<2>().norm();
    const Eigen::Vector3d to_target_W = target_now_W - s.position_W;
    const double yaw_error = wrapAngle(std::atan2(to_target_W.y(), to_target_W.x()) - s.yaw_rad);

    std::vector<ObstacleSample> obstacles;
    double clearance = inf;
    for (const CylinderObstacle& o : config.obstacles) {
      CylinderObstacle moved = o;
      moved.center_W += o.velocity_W * t_target;
      obstacles.push_back(sampleCylinder(moved, s.position_W, config.hull_radius_m));
      clearance = std::min(clearance, obstacles.back().clearance_m);
    }
    if (!hovering) {
      result.min_clearance_m = std::min(result.min_clearance_m, clearance);
      result.closest_approach_m = std::min(result.closest_approach_m, target_distance);
    }
    const double band_error = std::abs(target_distance - r_s);
    final_band_error = band_error;
    bearing_now = std::atan2(s.position_W.y() - target_now_W.y(), s.position_W.x() - target_now_W.x());
    if (!hovering && t >= tracking_from_s && !have_bearing_start) {
      have_bearing_start = true;
      bearing_start = bearing_now;
    }
    if (!hovering && t >= tracking_from_s) {
      tracking_sq_sum += band_error * band_error;
      yaw_sq_sum += yaw_error * yaw_error;
      ++tracking_count;
      result.tracking_max_m = std::max(result.tracking_max_m, band_error);
    }
    if (!hovering && band_error > config.settle_band_m) {
      last_outside_band_s = t;
      ever_outside = true;
    }

    if (config.mocap_filter) {
      // A mocap frame: the true pose plus noise through the filter; the controller sees its estimate.
      if (t + 1e-12 >= next_mocap_s) {
        next_mocap_s += 1.0 / config.mocap_rate_hz;
        const Eigen::Vector3d noisy(s.position_W.x() + config.mocap_noise_m * mocap_normal(mocap_rng),
                                    s.position_W.y() + config.mocap_noise_m * mocap_normal(mocap_rng),
                                    s.position_W.z() + config.mocap_noise_m * mocap_normal(mocap_rng));
        mocap.update(t, noisy, Eigen::Quaterniond(Eigen::AngleAxisd(s.yaw_rad, Eigen::Vector3d::UnitZ())));
      }
      DynamicsState filtered = s;
      if (mocap.initialized()) {
        filtered.position_W = mocap.estimate().position_W;
        filtered.velocity_W = mocap.estimate().velocity_W;
        filtered.yaw_rad = mocap.estimate().yaw_rad;
      }
      history.emplace_back(t, filtered);
    } else {
      history.emplace_back(t, s);
    }
    while (history.size() > 1 && history[1].first <= t - config.measurement_latency_s + 1e-12) history.pop_front();
    target_history.emplace_back(t, target_now);
    while (target_history.size() > 1 && target_history[1].first <= t - config.measurement_latency_s + 1e-12) {
      target_history.pop_front();
    }

    if (t + 1e-12 >= next_control_s) {
      next_control_s += control_period;
      const DynamicsState& seen = history.front().second;  // what mocap reports now
      DroneState measured;
      measured.position_W = seen.position_W;
      measured.velocity_W = seen.velocity_W;
      measured.yaw_rad = seen.yaw_rad;
      std::vector<ObstacleSample> seen_obstacles;
      for (const CylinderObstacle& o : config.obstacles) {
        CylinderObstacle moved = o;
        moved.center_W += o.velocity_W * std::max(0.0, t - config.measurement_latency_s);
        seen_obstacles.push_back(sampleCylinder(moved, seen.position_W, config.hull_radius_m));
      }
      TargetState target = target_history.front().second;  // as mocap reports it now
      if (!hovering) target.preferred_bearing_rad = anchor.update(measured.position_W, target.position_W, target.velocity_W,
                                                   config.field.standoff_radius_m,
                                                   config.field.ring_restoring_fade_speed_mps);
      MappingInput in;
      in.velocity_W = measured.velocity_W;
      in.yaw_rad = measured.yaw_rad;
      in.stamp_s = t;
      in.measurement_age_s = config.measurement_latency_s;
      // The field acts on the state the command will meet (MappingConfig::predict_position).
      const MappingPrediction ahead = mapper.predict(in);
      // As ControllerCore: the approach brakes on the way to last step's goal (the trim's share of it).
      field.setAuthority(mapper.approachAuthorityRatio(
          have_field_goal ? Eigen::Vector2d((last_field_goal_W - measured.position_W).head<2>()) : Eigen::Vector2d::Zero(),
          measured.yaw_rad));
      field.setLoopDelay(mapper.modelInUse().latency_s + mapper.modelInUse().tilt_time_constant_s);
      if (!hovering) maneuver.abort();  // TRACK ends it, as ControllerCore does
      if (maneuver.running() && maneuver.update(t, mapper.estimate())) {
        result.maneuver_done_s = t;
        result.maneuver_identified = maneuver.identified();
        const double wanted = tiltLimitForNominalAuthority(DroneLimits().euler_angle_max_rad, mapper.authorityRatio());
        if (config.auto_tilt_limit && maneuver.identified() && mapper.modelInUse().identified &&
            tiltLimitRaiseWorthwhile(limits.euler_angle_max_rad, wanted, config.tilt_limit_min_gain)) {
          // As the full stack: firmware hover, the new limit on the drone, then on the mapping.
          limits.euler_angle_max_rad = wanted;
          const DynamicsState now = drone.state();
          drone = DroneDynamics(config.dynamics, limits);
          drone.reset(now);
          drone.setHover();
          in_flight.clear();
          mapper.setTiltLimit(wanted);
          commands_resume_s = t + config.tilt_limit_switch_s;
        }
      }
      DroneState predicted = measured;
      predicted.position_W += ahead.displacement_W;
      predicted.velocity_W = ahead.velocity_W;
      target.position_W += target.velocity_W * ahead.horizon_s;
      FieldOutput out;
      if (hovering && maneuver.running()) {
        // The identification manoeuvre: follow its reference, keeping the hover heading.
        const IdentificationManeuver::Reference ref = maneuver.reference(t);
        const Eigen::Vector3d ahead_W(std::cos(hold_yaw_rad), std::sin(hold_yaw_rad), 0.0);
        out = field.follow(predicted, hold_point_W + ref.offset_W, ref.velocity_W,
                           predicted.position_W + 100.0 * ahead_W, seen_obstacles);
      } else {
        out = hovering ? field.hold(predicted, hold_point_W, hold_yaw_rad, seen_obstacles)
                       : field.track(predicted, target, seen_obstacles);
      }
      last_field_goal_W = out.goal_W;
      have_field_goal = true;
      in.velocity_command_W = out.v_command_W;
      in.yaw_rate_command_radps = out.yaw_rate_command_radps;
      const MappingOutput mapped = mapper.map(in);
      if (mapped.model.identified && result.identified_from_s < 0.0) result.identified_from_s = std::max(0.0, t);
      const bool within = std::abs(mapped.model.drag_per_s / config.dynamics.drag_per_s - 1.0) <= 0.1 &&
                          std::abs(mapped.model.thrust_speed_mps / config.dynamics.thrust_speed_mps - 1.0) <= 0.1;
      if (within && !last_within) result.within_10pct_from_s = std::max(0.0, t);
      if (!within) result.within_10pct_from_s = -1.0;
      last_within = within;
      result.final_estimate = mapped.estimate;
      result.final_model = mapped.model;
      if (t < commands_resume_s) {
        // the firmware hovers while the tilt limit changes: nothing is sent
      } else if (!link.dropAt()) {
        last_apply_s = std::max(last_apply_s, t + link.commandDelay(config.command_latency_s));
        in_flight.push_back({last_apply_s, mapped.command});
      }

      ClosedLoopSample sample;
      sample.t_s = t;
      sample.position_W = s.position_W;
      sample.velocity_W = s.velocity_W;
      sample.yaw_rad = s.yaw_rad;
      sample.target_distance_m = target_distance;
      sample.min_clearance_m = clearance;
      sample.command = mapped.command;
      if (!hovering) result.samples.push_back(sample);
    }
    while (!in_flight.empty() && in_flight.front().apply_at_s <= t + 1e-12) {
      drone.setCommand(in_flight.front().command);
      in_flight.pop_front();
    }
    if (config.wind_gust_mps2 > 0.0) {
      // The emulator's gusts: stationary standard deviation wind_gust_mps2 per horizontal axis.
      std::normal_distribution<double> normal(0.0, 1.0);
      const double tau = config.wind_gust_time_constant_s, dt = config.physics_dt_s;
      const double kick = config.wind_gust_mps2 * std::sqrt(2.0 * dt / tau);
      for (int axis = 0; axis < 2; ++axis) wind_W[axis] += -wind_W[axis] / tau * dt + kick * normal(wind_rng);
      drone.setDisturbance(wind_W);
    }
    if (k < steps) drone.step(config.physics_dt_s);
  }

  result.tilt_limit_rad = limits.euler_angle_max_rad;
  result.final_error_m = final_band_error;
  result.ring_drift_m = have_bearing_start ? r_s * std::abs(wrapAngle(bearing_now - bearing_start)) : 0.0;
  result.tracking_rms_m = tracking_count > 0 ? std::sqrt(tracking_sq_sum / tracking_count) : 0.0;
  result.yaw_rms_rad = tracking_count > 0 ? std::sqrt(yaw_sq_sum / tracking_count) : 0.0;
  result.reached = result.final_error_m <= config.settle_band_m;
  result.settling_time_s = result.reached ? (ever_outside ? last_outside_band_s : 0.0) : -1.0;
  result.overshoot_m = std::max(0.0, r_s - result.closest_approach_m);
  result.min_center_distance_m = result.min_clearance_m + config.hull_radius_m;
  result.entered_safety_margin = result.min_clearance_m < config.field.safety_margin_m;
  return result;
}

namespace {

ClosedLoopConfig experimentBase(MappingKind mapping, double start_distance_m) {
  ClosedLoopConfig c;
  c.field = recommendedFieldConfig(mapping);
  c.mapping.kind = mapping;
  c.initial.position_W = Eigen::Vector3d(-start_distance_m, 0.0, c.field.tracking_altitude_m);
  c.initial.yaw_rad = 0.0;  // facing the target
  c.target.position_W = Eigen::Vector3d::Zero();
  return c;
}

}  // namespace

ClosedLoopConfig experiment1(MappingKind mapping) { return experimentBase(mapping, 4.2); }

ClosedLoopConfig experiment2(MappingKind mapping) {
  ClosedLoopConfig c = experimentBase(mapping, 5.2);
  c.duration_s = 15.0;
  CylinderObstacle pole;
  pole.id = "pole";
  pole.center_W = Eigen::Vector3d(-2.6, 0.0, 0.0);  // exactly on the line, halfway
  pole.radius_m = 0.2;
  c.obstacles.push_back(pole);
  return c;
}

namespace {

YAML::Node findNamed(const YAML::Node& list, const std::string& name, const std::string& what) {
  if (!list.IsSequence()) throw std::invalid_argument(what + " must be a list");
  for (const YAML::Node& n : list) {
    if (n["name"] && n["name"].as<std::string>() == name) return n;
  }
  throw std::invalid_argument(what + " has no entry named '" + name + "'");
}

double numberOr(const YAML::Node& n, const char* key, double fallback) {
  return n[key] ? n[key].as<double>() : fallback;
}

}  // namespace

ClosedLoopConfig experimentFromScenario(const std::string& scenario_file, const std::string& drone, MappingKind mapping) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(scenario_file);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("scenario " + scenario_file + ": " + e.what());
  }
  const std::string where = "scenario " + scenario_file;
  const YAML::Node d = findNamed(doc["drones"], drone, where + ": drones");
  if (!d["target"]) throw std::invalid_argument(where + ": drones." + drone + ".target missing");
  const std::string target = d["target"].as<std::string>();
  const YAML::Node bodies = doc["bodies"];
  const YAML::Node t = findNamed(bodies, target, where + ": bodies");
  if (!t["trajectory"]) throw std::invalid_argument(where + ": bodies." + target + ".trajectory missing");

  ClosedLoopConfig c;
  c.field = recommendedFieldConfig(mapping);
  c.mapping.kind = mapping;
  c.initial.position_W = Eigen::Vector3d(numberOr(d, "x", 0.0), numberOr(d, "y", 0.0), c.field.tracking_altitude_m);
  c.initial.yaw_rad = numberOr(d, "yaw", 0.0);
  c.target_trajectory = std::shared_ptr<Trajectory>(makeTrajectory(t["trajectory"]).release());
  const TrajectorySample t0 = c.target_trajectory->sample(0.0);
  c.target.position_W = t0.position_W;
  const YAML::Node e = doc["experiment"];
  if (e) {
    c.duration_s = numberOr(e, "duration_s", c.duration_s);
    if (e["skip_s"]) c.tracking_from_s = e["skip_s"].as<double>();
    if (e["obstacles"] && e["obstacles"][drone]) {
      const std::string obstacle = e["obstacles"][drone].as<std::string>();
      const YAML::Node o = findNamed(bodies, obstacle, where + ": bodies");
      if (!o["trajectory"] || !o["dimensions"]) {
        throw std::invalid_argument(where + ": obstacle " + obstacle + " needs a trajectory and dimensions");
      }
      CylinderObstacle pole;
      pole.id = obstacle;
      pole.center_W = makeTrajectory(o["trajectory"])->sample(0.0).position_W;
      pole.radius_m = o["dimensions"][0].as<double>();
      c.obstacles.push_back(pole);
    }
  }
  return c;
}

}  // namespace pf_tracker
