// ROS parameters <-> ControllerConfig for ControllerNodelet (read once in onInit; dynamic_reconfigure
// gains converted both ways). Every parameter is optional and defaults to the core struct's default;
// a present but invalid value throws std::invalid_argument naming the parameter.
#pragma once

#include "pf_tracker/ControllerGainsConfig.h"
#include "pf_tracker/core/control/field_config.hpp"
#include "pf_tracker/core/control/controller_core.hpp"

#include <ros/node_handle.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace pf_tracker {
namespace controller_params {

inline void get(const ros::NodeHandle& nh, const std::string& name, double& value) {
  if (nh.hasParam(name) && !nh.getParam(name, value)) {
    throw std::invalid_argument("parameter " + nh.resolveName(name) + " must be a number");
  }
}

inline void get(const ros::NodeHandle& nh, const std::string& name, int& value) {
  if (nh.hasParam(name) && !nh.getParam(name, value)) {
    throw std::invalid_argument("parameter " + nh.resolveName(name) + " must be an integer");
  }
}

inline void get(const ros::NodeHandle& nh, const std::string& name, bool& value) {
  if (nh.hasParam(name) && !nh.getParam(name, value)) {
    throw std::invalid_argument("parameter " + nh.resolveName(name) + " must be a bool");
  }
}

inline void getVector(const ros::NodeHandle& nh, const std::string& name, Eigen::Vector3d& value) {
  if (!nh.hasParam(name)) return;
  std::vector<double> v;
  if (!nh.getParam(name, v) || v.size() != 3) {
    throw std::invalid_argument("parameter " + nh.resolveName(name) + " must be a list of 3 numbers");
  }
  value = Eigen::Vector3d(v[0], v[1], v[2]);
}

/// Reads the whole configuration from the private handle (names as in doc/readme/controller.md).
/// Missed frames of a known-rate mocap after which the own state counts as lost.
constexpr double kMissedMocapFrames = 3.0;

/// ~mocap_rate_hz: the mocap's frame rate [Hz], 0 = unknown (the default). Throws when negative.
inline double mocapRateHz(const ros::NodeHandle& pnh) {
  double rate_hz = 0.0;
  get(pnh, "mocap_rate_hz", rate_hz);
  if (!(rate_hz >= 0.0 && rate_hz <= 2000.0)) {
    throw std::invalid_argument("~mocap_rate_hz must be in [0, 2000] Hz (0 = unknown), got " + std::to_string(rate_hz));
  }
  return rate_hz;
}

inline ControllerConfig load(const ros::NodeHandle& pnh) {
  ControllerConfig c;
  std::string kind = toString(c.mapping.kind);
  pnh.param<std::string>("mapping", kind, kind);
  c.mapping.kind = parseMappingKind(kind);
  // each mapping starts from its own recommended gains; parameters override them one by one
  c.field = recommendedFieldConfig(c.mapping.kind);
  FieldConfig& f = c.field;
  get(pnh, "lambda1_per_s", f.lambda1_per_s);
  get(pnh, "lambda1_lagged_per_s", f.lambda1_lagged_per_s);
  get(pnh, "lambda1_full_until_s", f.lambda1_full_until_s);
  get(pnh, "lambda1_lagged_from_s", f.lambda1_lagged_from_s);
  get(pnh, "lambda2", f.lambda2);
  get(pnh, "approach_accel_mps2", f.approach_accel_mps2);
  get(pnh, "approach_scales_with_authority", f.approach_scales_with_authority);
  get(pnh, "eta1_m4ps", f.eta1_m4ps);
  get(pnh, "eta2", f.eta2);
  get(pnh, "influence_distance_m", f.influence_distance_m);
  get(pnh, "safety_margin_m", f.safety_margin_m);
  get(pnh, "min_clearance_m", f.min_clearance_m);
  get(pnh, "repulsion_stiffness_max_per_s", f.repulsion_stiffness_max_per_s);
  get(pnh, "standoff_radius_m", f.standoff_radius_m);
  get(pnh, "speed_limit_mps", f.speed_limit_mps);
  get(pnh, "yaw_gain_per_s", f.yaw_gain_per_s);
  get(pnh, "yaw_rate_limit_radps", f.yaw_rate_limit_radps);
  get(pnh, "tracking_altitude_m", f.tracking_altitude_m);
  get(pnh, "escape_gain", f.escape_gain);
  get(pnh, "collinear_tolerance", f.collinear_tolerance);
  get(pnh, "ring_restoring_gain", f.ring_restoring_gain);
  get(pnh, "ring_restoring_max_rad", f.ring_restoring_max_rad);
  get(pnh, "ring_restoring_fade_speed_mps", f.ring_restoring_fade_speed_mps);

  MappingConfig& m = c.mapping;
  get(pnh, "euler_angle_max", m.limits.euler_angle_max_rad);
  // ardrone_autonomy's unit for control_vz_max is mm/s (the same parameter the driver reads)
  double vz_max_mmps = m.limits.control_vz_max_mps * 1000.0;
  get(pnh, "control_vz_max", vz_max_mmps);
  m.limits.control_vz_max_mps = vz_max_mmps / 1000.0;
  get(pnh, "control_yaw", m.limits.control_yaw_radps);
  get(pnh, "paper_tilt_per_mps", m.paper_tilt_per_mps);
  get(pnh, "paper_climb_per_mps", m.paper_climb_per_mps);
  get(pnh, "velocity_loop_gain_per_s", m.velocity_loop_gain_per_s);
  get(pnh, "velocity_loop_lag_product", m.velocity_loop_lag_product);
  get(pnh, "approach_tilt_credit", m.approach_tilt_credit);
  get(pnh, "approach_counts_trim", m.approach_counts_trim);
  get(pnh, "velocity_loop_gain_min_per_s", m.velocity_loop_gain_min_per_s);
  get(pnh, "prediction_horizon_s", m.prediction_horizon_s);
  get(pnh, "drag_per_s", m.drag_per_s);
  get(pnh, "thrust_speed_mps", m.thrust_speed_mps);
  get(pnh, "tilt_time_constant_s", m.tilt_time_constant_s);
  // Adaptation (issue 12): identification, trim estimate, latency-aware heading.
  get(pnh, "identify", m.identify);
  get(pnh, "identify_min_confidence", m.identify_min_confidence);
  get(pnh, "identify_release_confidence", m.identify_release_confidence);
  get(pnh, "trim_compensation", m.trim_compensation);
  get(pnh, "paper_trim", m.paper_trim);
  get(pnh, "trim_time_constant_s", m.trim_time_constant_s);
  get(pnh, "trim_max_rad", m.trim_max_rad);
  get(pnh, "heading_prediction", m.heading_prediction);
  get(pnh, "predict_position", m.predict_position);
  get(pnh, "identifier/bound_low", m.identifier.bound_low);
  get(pnh, "identifier/bound_high", m.identifier.bound_high);
  get(pnh, "identifier/min_excitation", m.identifier.min_excitation);
  get(pnh, "identifier/forgetting", m.identifier.forgetting);
  get(pnh, "identifier/window_s", m.identifier.window_s);
  get(pnh, "identifier/min_updates", m.identifier.min_updates);
  // The mocap filter the odometry came through (the mocap nodelet's ~jerk_psd / position noise); 0: none.
  get(pnh, "identifier/velocity_filter_jerk_psd", m.identifier.velocity_filter_jerk_psd);
  get(pnh, "identifier/velocity_filter_noise_m", m.identifier.velocity_filter_noise_m);

  GeofenceConfig& g = c.geofence;
  getVector(pnh, "geofence/min", g.min_W);
  getVector(pnh, "geofence/max", g.max_W);
  get(pnh, "geofence/goal_margin_m", g.goal_margin_m);
  get(pnh, "geofence/stop_margin_m", g.stop_margin_m);
  get(pnh, "geofence/brake_gain_per_s", g.brake_gain_per_s);

  MissionConfig& mi = c.mission;
  get(pnh, "battery_land_percent", mi.battery_land_percent);
  get(pnh, "battery_takeoff_percent", mi.battery_takeoff_percent);
  get(pnh, "takeoff_timeout_s", mi.takeoff_timeout_s);
  get(pnh, "landing_timeout_s", mi.landing_timeout_s);
  get(pnh, "require_navdata", mi.require_navdata);
  get(pnh, "reset_clear_timeout_s", mi.reset_clear_timeout_s);
  get(pnh, "own_lost_land_after_s", mi.own_lost_land_after_s);

  get(pnh, "own_stale_after_s", c.own_stale_after_s);
  // A known mocap rate: the own state is lost after kMissedMocapFrames missed frames plus the mocap's
  // own latency (stamp -> arrival), instead of the rate-agnostic own_stale_after_s (README, failsafe).
  const double rate_hz = mocapRateHz(pnh);
  if (rate_hz > 0.0) {
    double mocap_latency_s = 0.01;
    get(pnh, "mocap_latency_s", mocap_latency_s);
    if (!(mocap_latency_s >= 0.0 && mocap_latency_s < 1.0)) {
      throw std::invalid_argument("~mocap_latency_s must be in [0, 1) s, got " + std::to_string(mocap_latency_s));
    }
    c.own_stale_after_s = kMissedMocapFrames / rate_hz + mocap_latency_s;
  }
  get(pnh, "target_stale_after_s", c.target_stale_after_s);
  get(pnh, "slot_stale_after_s", c.slot_stale_after_s);  // formation slot (FormationNodelet)
  get(pnh, "navdata_brake", c.navdata_brake);
  get(pnh, "navdata_brake_full_tilt_mps", c.navdata_brake_full_tilt_mps);
  get(pnh, "navdata_brake_until_mps", c.navdata_brake_until_mps);
  get(pnh, "navdata_brake_max_age_s", c.navdata_brake_max_age_s);
  get(pnh, "infeasible_hold_after_s", c.infeasible_hold_after_s);
  get(pnh, "infeasible_release_after_s", c.infeasible_release_after_s);
  get(pnh, "navdata_stale_after_s", c.navdata_stale_after_s);
  get(pnh, "obstacles_stale_after_s", c.obstacles_stale_after_s);
  get(pnh, "obstacles_hover_after_s", c.obstacles_hover_after_s);
  SafetyConfig& s = c.safety;  // its geofence and speed limits come from the parameters above
  get(pnh, "safety/enabled", s.enabled);
  get(pnh, "safety/static_margin_m", s.static_margin_m);
  get(pnh, "safety/body_margin_m", s.body_margin_m);
  get(pnh, "safety/peer_horizontal_m", s.peer_horizontal_m);
  get(pnh, "safety/peer_vertical_m", s.peer_vertical_m);
  get(pnh, "safety/peer_margin_m", s.peer_margin_m);
  get(pnh, "safety/tracking_buffer_m", s.tracking_buffer_m);
  get(pnh, "safety/reaction_time_s", s.reaction_time_s);
  get(pnh, "safety/vertical_reaction_time_s", s.vertical_reaction_time_s);
  get(pnh, "safety/horizontal_decel_mps2", s.horizontal_decel_mps2);
  get(pnh, "safety/horizontal_decel_fraction", s.horizontal_decel_fraction);
  get(pnh, "safety/vertical_decel_mps2", s.vertical_decel_mps2);
  get(pnh, "safety/max_measurement_age_s", s.max_measurement_age_s);
  get(pnh, "safety/peer_priority_bias", s.peer_priority_bias);
  get(pnh, "safety/dodge_gain", s.dodge_gain);
  OdometryCrosscheckConfig& oc = c.odometry_crosscheck;
  get(pnh, "odometry_crosscheck/enabled", oc.enabled);
  get(pnh, "odometry_crosscheck/window_s", oc.window_s);
  get(pnh, "odometry_crosscheck/tolerance_m", oc.tolerance_m);
  get(pnh, "odometry_crosscheck/speed_fraction", oc.speed_fraction);
  get(pnh, "odometry_crosscheck/timing_uncertainty_s", oc.timing_uncertainty_s);
  get(pnh, "odometry_crosscheck/confirm_samples", oc.confirm_samples);
  get(pnh, "odometry_crosscheck/navdata_max_gap_s", oc.navdata_max_gap_s);
  get(pnh, "require_obstacles", c.require_obstacles);
  // The identification flight after takeoff (issue 12, doc/readme/ident.md).
  get(pnh, "identify_after_takeoff", c.identify_after_takeoff);
  get(pnh, "auto_tilt_limit", c.auto_tilt_limit);
  get(pnh, "tilt_limit_min_gain", c.tilt_limit_min_gain);
  get(pnh, "tilt_limit_timeout_s", c.tilt_limit_timeout_s);
  get(pnh, "maneuver/amplitude_m", c.maneuver.amplitude_m);
  get(pnh, "maneuver/period_s", c.maneuver.period_s);
  get(pnh, "maneuver/periods_per_axis", c.maneuver.periods_per_axis);
  get(pnh, "maneuver/max_duration_s", c.maneuver.max_duration_s);
  get(pnh, "maneuver/min_confidence", c.maneuver.min_confidence);
  get(pnh, "target_keepout_m", c.target_keepout_m);
  get(pnh, "target_keepout_gain_per_s", c.target_keepout_gain_per_s);
  if (pnh.hasParam("preferred_bearing_deg")) {  // absent: the bearing at which it entered TRACK
    double deg = 0.0;
    get(pnh, "preferred_bearing_deg", deg);
    c.preferred_bearing_rad = deg * M_PI / 180.0;
  }
  c.validate();
  return c;
}

/// The run-time gains of c as a dynamic_reconfigure config.
inline ControllerGainsConfig toGains(const ControllerConfig& c) {
  ControllerGainsConfig g = ControllerGainsConfig::__getDefault__();
  g.lambda1_per_s = c.field.lambda1_per_s;
  g.lambda2 = c.field.lambda2;
  g.approach_accel_mps2 = c.field.approach_accel_mps2;
  g.eta1_m4ps = c.field.eta1_m4ps;
  g.eta2 = c.field.eta2;
  g.influence_distance_m = c.field.influence_distance_m;
  g.safety_margin_m = c.field.safety_margin_m;
  g.standoff_radius_m = c.field.standoff_radius_m;
  g.speed_limit_mps = c.field.speed_limit_mps;
  g.yaw_gain_per_s = c.field.yaw_gain_per_s;
  g.tracking_altitude_m = c.field.tracking_altitude_m;
  g.escape_gain = c.field.escape_gain;
  g.mapping = toString(c.mapping.kind);
  g.paper_tilt_per_mps = c.mapping.paper_tilt_per_mps;
  g.velocity_loop_gain_per_s = c.mapping.velocity_loop_gain_per_s;
  g.prediction_horizon_s = c.mapping.prediction_horizon_s;
  return g;
}

/// base with the run-time gains of g applied (fields not in the GUI are kept).
inline void applyGains(const ControllerGainsConfig& g, FieldConfig& f, MappingConfig& m) {
  f.lambda1_per_s = g.lambda1_per_s;
  f.lambda2 = g.lambda2;
  f.approach_accel_mps2 = g.approach_accel_mps2;
  f.eta1_m4ps = g.eta1_m4ps;
  f.eta2 = g.eta2;
  f.influence_distance_m = g.influence_distance_m;
  f.safety_margin_m = g.safety_margin_m;
  f.standoff_radius_m = g.standoff_radius_m;
  f.speed_limit_mps = g.speed_limit_mps;
  f.yaw_gain_per_s = g.yaw_gain_per_s;
  f.tracking_altitude_m = g.tracking_altitude_m;
  f.escape_gain = g.escape_gain;
  m.kind = parseMappingKind(g.mapping);
  m.paper_tilt_per_mps = g.paper_tilt_per_mps;
  m.velocity_loop_gain_per_s = g.velocity_loop_gain_per_s;
  m.prediction_horizon_s = g.prediction_horizon_s;
}

}  // namespace controller_params
}  // namespace pf_tracker
