// Frame helpers shared by the field, the command mappings and the emulated dynamics.
// World frame W: ENU, z up. Body frame B of a drone: x forward, y left, z up (REP-103), rotated
// from W by the yaw psi about z (roll and pitch are ignored: the command frame of the AR.Drone is
// the yaw-only "heading" frame).
#pragma once

#include <Eigen/Core>

namespace pf_tracker {

/// Wraps an angle to (-pi, pi] [rad]. Throws std::invalid_argument("angle_rad must be finite ...").
double wrapAngle(double angle_rad);

/// World to body (paper eq. 11, corrected: the print uses p_d for both components):
///   v_xb =  v_x cos(psi) + v_y sin(psi)
///   v_yb = -v_x sin(psi) + v_y cos(psi),   v_zb = v_z.
Eigen::Vector3d worldToBody(const Eigen::Vector3d& v_W, double yaw_rad);

/// Inverse of worldToBody.
Eigen::Vector3d bodyToWorld(const Eigen::Vector3d& v_B, double yaw_rad);

/// Scales v down to |v| <= max_norm keeping its direction (unchanged when already inside).
/// max_norm must be >= 0 and finite (throws std::invalid_argument naming "max_norm").
Eigen::Vector3d saturate(const Eigen::Vector3d& v, double max_norm);

/// Same in the horizontal plane only: (x, y) scaled to |(x, y)| <= max_norm, z untouched.
Eigen::Vector3d saturateHorizontal(const Eigen::Vector3d& v, double max_norm);

/// Scalar clamp to [-limit, limit].
double saturate(double value, double limit);

}  // namespace pf_tracker
