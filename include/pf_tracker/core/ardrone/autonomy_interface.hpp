// ardrone_autonomy's service and odometry semantics, no ROS (ARDRONE_PROTOCOL.md section 6):
// its LED ids 0..13 and the firmware ids they stand for, the default flight-animation durations
// (the SDK's MAYDAY_TIMEOUT) and the odometry integrated from the demo velocities.
#pragma once

#include <array>
#include <cstdint>

#include "pf_tracker/core/ardrone/navdata.hpp"

namespace pf_tracker {
namespace ardrone {

/// ardrone_autonomy's LedAnim.srv type 0..13 -> the firmware's LED animation id (its ledAnimMap:
/// 0..10 unchanged, 11 LEFT_GREEN_RIGHT_RED = 18, 12 LEFT_RED_RIGHT_GREEN = 19, 13 BLINK_STANDARD = 20).
/// Throws std::invalid_argument naming the type outside 0..13 (ardrone_autonomy silently takes it
/// modulo 14; a wrong id here is refused instead).
int firmwareLedAnimation(int autonomy_type);
constexpr int kAutonomyLedTypes = 14;

/// The SDK's default duration of flight animation 0..19 [ms] (MAYDAY_TIMEOUT in config.h), used
/// when setflightanimation asks for duration 0. Throws std::invalid_argument outside 0..19.
int defaultFlightAnimationMs(int animation);

/// ardrone/odometry: position integrated from the demo body velocities and yaw, altitude and
/// attitude from the demo option, frame "odom" (x, y start at 0). Unlike ardrone_autonomy, whose
/// integration rotates by +psi although psi grows clockwise (mirrored under yaw), the velocity is
/// rotated by the REP-103 yaw it publishes in the same message.
class AutonomyOdometry {
 public:
  struct Pose {
    double x_m = 0, y_m = 0, z_m = 0;               ///< odom frame (REP-103)
    double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;  ///< REP-103
    double vx_mps = 0, vy_mps = 0, vz_mps = 0;        ///< body frame: forward, left, up
  };
  /// Integrates over the time since the previous packet (t_s from the receive clock; the first call
  /// only starts the clock; a non-increasing t_s integrates nothing). Demo values must be finite
  /// (std::invalid_argument otherwise; the pose is left unchanged).
  const Pose& update(const NavdataDemo& demo, double t_s);
  const Pose& pose() const { return pose_; }
  void reset() { *this = AutonomyOdometry(); }

 private:
  Pose pose_;
  bool have_last_ = false;
  double last_t_s_ = 0;
};

}  // namespace ardrone
}  // namespace pf_tracker
