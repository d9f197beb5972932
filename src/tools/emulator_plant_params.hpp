// The emulated airframe and link as a parameter dict `plant` (ardrone_emulator): how the emulated
// AR.Drone differs from the identified model the `model` mapping inverts. Keys (units in the names):
//   dynamics:  drag_per_s 0.58, thrust_speed_mps 17.8, tilt_time_constant_s 0.1, vertical_rate_per_s 1.4,
//              yaw_time_constant_s 0.1, hover_brake_per_s 2.0,
//              trim_roll_deg 0, trim_pitch_deg 0 (bad flat trim, REP-103 signs),
//              hover_drift_mps 0, hover_drift_heading_deg 0 (own hover drifts at this world velocity)
//   link:      command_latency_s 0.1, latency_jitter_s 0, jitter_distribution uniform|normal|exponential,
//              link_seed 1 (drone i uses link_seed + i), at_loss_rate 0, navdata_loss_rate 0,
//              navdata_velocity_noise_mps 0, navdata_altitude_noise_m 0, navdata_attitude_noise_deg 0
//   wind:      wind_gust_mps2 0, wind_gust_time_constant_s 2
// Defaults are today's emulator (the identified model, a perfect link). An unknown key or a value of
// the wrong type throws std::invalid_argument naming it; ranges are checked by the core's validate().
#pragma once

#include <ros/ros.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

namespace pf_tracker {

inline double plantNumber(XmlRpc::XmlRpcValue& v, const std::string& where) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  throw std::invalid_argument(where + " must be a number");
}

/// Applies every key of the dict `plant` (see above) to config; `where` names it in errors.
inline void applyPlant(XmlRpc::XmlRpcValue& plant, ardrone::EmulatedDroneConfig& config, const std::string& where) {
  if (plant.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    throw std::invalid_argument(where + " must be a dict of plant parameters");
  }
  constexpr double kDeg = M_PI / 180.0;
  DynamicsParams& d = config.dynamics;
  LinkImpairmentConfig& l = config.link;
  for (auto it = plant.begin(); it != plant.end(); ++it) {
    const std::string& key = it->first;
    const std::string field = where + "." + key;
    XmlRpc::XmlRpcValue& v = it->second;
    if (key == "jitter_distribution") {
      if (v.getType() != XmlRpc::XmlRpcValue::TypeString) throw std::invalid_argument(field + " must be a string");
      l.jitter_distribution = parseJitterDistribution(static_cast<std::string>(v), field);
      continue;
    }
    const double x = plantNumber(v, field);
    if ((key == "trim_roll_deg" || key == "trim_pitch_deg") && !(std::abs(x) <= 0.2 / kDeg)) {
      throw std::invalid_argument(field + " must be within +-11.4 deg, got " + std::to_string(x));
    }
    if (key == "drag_per_s") d.drag_per_s = x;
    else if (key == "thrust_speed_mps") d.thrust_speed_mps = x;
    else if (key == "tilt_time_constant_s") d.tilt_time_constant_s = x;
    else if (key == "vertical_rate_per_s") d.vertical_rate_per_s = x;
    else if (key == "yaw_time_constant_s") d.yaw_time_constant_s = x;
    else if (key == "hover_brake_per_s") d.hover_brake_per_s = x;
    else if (key == "trim_roll_deg") d.trim_roll_rad = x * kDeg;
    else if (key == "trim_pitch_deg") d.trim_pitch_rad = x * kDeg;
    else if (key == "hover_drift_mps") d.hover_drift_mps = x;
    else if (key == "hover_drift_heading_deg") d.hover_drift_heading_rad = x * kDeg;
    else if (key == "command_latency_s") config.command_latency_s = x;
    else if (key == "latency_jitter_s") l.latency_jitter_s = x;
    else if (key == "link_seed") l.seed = static_cast<std::uint32_t>(x);
    else if (key == "at_loss_rate") l.at_loss_rate = x;
    else if (key == "navdata_loss_rate") l.navdata_loss_rate = x;
    else if (key == "navdata_velocity_noise_mps") l.navdata_velocity_noise_mps = x;
    else if (key == "navdata_altitude_noise_m") l.navdata_altitude_noise_m = x;
    else if (key == "navdata_attitude_noise_deg") l.navdata_attitude_noise_rad = x * kDeg;
    else if (key == "wind_gust_mps2") config.wind_gust_mps2 = x;
    else if (key == "wind_gust_time_constant_s") config.wind_gust_time_constant_s = x;
    else throw std::invalid_argument(field + ": unknown plant parameter (see doc/readme/ardrone.md, 'The emulated plant')");
  }
}

}  // namespace pf_tracker
