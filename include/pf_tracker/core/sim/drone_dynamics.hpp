// Emulated AR.Drone 2.0 flight dynamics (DESIGN.md section 5; tum_ardrone's identified model with
// the gains taken from the configured firmware limits). Pure C++ + Eigen, no ROS, no I/O, no clock:
// the caller steps it. Used by the core closed-loop simulation and by ardrone_emulator.
//
// Not modelled here (the emulator's job): command latency, takeoff/landing state machine, battery,
// watchdog, emergency cut-out. Frames: world W is ENU (z up); yaw psi CCW from world +x.
// Angles use REP-103 signs: roll_rad > 0 = right side down (drifts toward body -y),
// pitch_rad > 0 = nose down (flies forward, body +x). The AR.Drone's navdata reports
// phi = roll and theta = -pitch (nose up positive), in millidegrees.
#pragma once

#include "pf_tracker/core/control/command_mapping.hpp"

#include <Eigen/Core>

namespace pf_tracker {

/// Model constants (DESIGN.md section 5). Defaults are tum_ardrone's identified values.
struct DynamicsParams {
  double tilt_time_constant_s = 0.1;      ///< roll/pitch follow fraction * euler_angle_max, lag [s]
  double drag_per_s = 0.58;               ///< c1: dv/dt = c1 (c2 f - v) horizontally [1/s]
  double thrust_speed_mps = 17.8;         ///< c2 [m/s]
  double vertical_rate_per_s = 1.4;       ///< dvz/dt = k (u_z control_vz_max - vz) [1/s]
  double yaw_time_constant_s = 0.1;       ///< yaw rate follows u_yaw * control_yaw, lag [s]
  /// Own hover (PCMD flag 0, or all-zero command): horizontal velocity loop of the firmware that
  /// brakes to zero, dv/dt = -k v as far as the tilt limit allows [1/s].
  double hover_brake_per_s = 2.0;
  double ground_height_m = 0.0;           ///< the drone cannot go below this z [m]
  // Imperfections of a real airframe (all zero = the identified model exactly):
  /// Constant attitude offset of a bad flat trim, added to every roll/pitch the drone flies,
  /// REP-103 signs (roll > 0 right side down, pitch > 0 nose down) [rad]. |trim| <= 0.2 rad.
  double trim_roll_rad = 0.0;
  double trim_pitch_rad = 0.0;
  /// The own hover (optical flow) brakes toward this world-frame drift velocity instead of zero:
  /// speed [m/s] (<= 1) and its heading CCW from world +x [rad].
  double hover_drift_mps = 0.0;
  double hover_drift_heading_rad = 0.0;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Full kinematic state, world frame.
struct DynamicsState {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
  double roll_rad = 0.0;                                 ///< REP-103: > 0 right side down [rad]
  double pitch_rad = 0.0;                                ///< REP-103: > 0 nose down [rad]
  double yaw_rad = 0.0;                                  ///< CCW from world +x, in (-pi, pi] [rad]
  double yaw_rate_radps = 0.0;                           ///< CCW positive [rad/s]
};

/// The AR.Drone 2.0 in flight. Typical use: setCommand(...) or setHover(), then step(dt) at >= 100 Hz.
class DroneDynamics {
 public:
  /// Throws std::invalid_argument naming the bad field of params or limits.
  DroneDynamics(const DynamicsParams& params, const DroneLimits& limits);

  /// Sets the state (e.g. after takeoff). Throws std::invalid_argument for a non-finite field.
  void reset(const DynamicsState& state);

  /// Progressive command (PCMD flag 1), fractions as cmd_vel (see CommandFractions). Each component
  /// must be finite (throws naming "command.linear_x" etc.); values outside [-1, 1] are clamped like
  /// the firmware does. An all-zero command is the own hover, as on the real drone.
  void setCommand(const CommandFractions& command);
  /// Own hover (PCMD flag 0): brake to zero velocity, hold altitude, stop turning.
  void setHover();
  bool hovering() const { return hover_; }

  /// Extra horizontal/vertical acceleration, e.g. a wind gust [m/s^2] (default zero).
  void setDisturbance(const Eigen::Vector3d& acceleration_W);

  /// Advances by dt_s (0 < dt_s <= 0.1; internally split into steps of at most 5 ms).
  /// Throws std::invalid_argument("dt_s ...") otherwise.
  void step(double dt_s);

  const DynamicsState& state() const { return state_; }
  /// Acceleration of the last sub-step, world frame [m/s^2] (for an IMU).
  const Eigen::Vector3d& acceleration_W() const { return acceleration_W_; }
  /// Horizontal unit-thrust component f of the current tilt, world frame (z = 0) [-].
  Eigen::Vector3d thrustTilt_W() const;

  const DynamicsParams& params() const { return params_; }
  const DroneLimits& limits() const { return limits_; }

 private:
  void subStep(double dt_s);

  DynamicsParams params_;
  DroneLimits limits_;
  DynamicsState state_;
  CommandFractions command_;
  bool hover_ = true;
  Eigen::Vector3d disturbance_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_W_ = Eigen::Vector3d::Zero();
};

}  // namespace pf_tracker
