#include "pf_tracker/core/ardrone/autonomy_interface.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pf_tracker {
namespace ardrone {

namespace {
// ardrone_autonomy teleop_twist.cpp ledAnimMap, as firmware LED_ANIMATION_IDS values.
constexpr std::array<int, kAutonomyLedTypes> kLedMap = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 19, 20};
// ARDroneLib Soft/Common/config.h MAYDAY_TIMEOUT.
constexpr std::array<int, 20> kMaydayTimeoutMs = {1000, 1000, 1000, 1000, 1000, 1000, 5000, 5000, 2000, 5000,
                                                 5000, 5000, 5000, 5000, 5000, 5000, 15,   15,   15,   15};
constexpr double kMdegToRad = M_PI / 180000.0;
}  // namespace

int firmwareLedAnimation(int autonomy_type) {
  if (autonomy_type < 0 || autonomy_type >= kAutonomyLedTypes) {
    throw std::invalid_argument("led animation type must be in 0..13 (ardrone_autonomy's LedAnim ids), got " +
                                std::to_string(autonomy_type));
  }
  return kLedMap[static_cast<std::size_t>(autonomy_type)];
}

int defaultFlightAnimationMs(int animation) {
  if (animation < 0 || animation >= static_cast<int>(kMaydayTimeoutMs.size())) {
    throw std::invalid_argument("flight animation type must be in 0..19, got " + std::to_string(animation));
  }
  return kMaydayTimeoutMs[static_cast<std::size_t>(animation)];
}

const AutonomyOdometry::Pose& AutonomyOdometry::update(const NavdataDemo& d, double t_s) {
  for (float v : {d.phi, d.theta, d.psi, d.vx, d.vy, d.vz}) {
    if (!std::isfinite(v)) throw std::invalid_argument("odometry: non-finite demo value");
  }
  if (!std::isfinite(t_s)) throw std::invalid_argument("odometry: non-finite time");
  Pose p = pose_;
  p.roll_rad = d.phi * kMdegToRad;
  p.pitch_rad = -d.theta * kMdegToRad;
  p.yaw_rad = -d.psi * kMdegToRad;
  p.vx_mps = d.vx / 1000.0;
  p.vy_mps = -d.vy / 1000.0;
  p.vz_mps = -d.vz / 1000.0;
  p.z_m = d.altitude / 1000.0;
  if (have_last_ && t_s > last_t_s_) {
    const double dt = t_s - last_t_s_;
    const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
    p.x_m += (c * p.vx_mps - s * p.vy_mps) * dt;
    p.y_m += (s * p.vx_mps + c * p.vy_mps) * dt;
  }
  if (!have_last_ || t_s > last_t_s_) last_t_s_ = t_s;
  have_last_ = true;
  pose_ = p;
  return pose_;
}

}  // namespace ardrone
}  // namespace pf_tracker
