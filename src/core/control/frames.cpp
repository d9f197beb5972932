#include "pf_tracker/core/control/frames.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <cmath>

namespace pf_tracker {

double wrapAngle(double angle_rad) {
  requireFinite("angle_rad", angle_rad);
  // remainder() gives [-pi, pi]; map -pi to +pi so the interval is (-pi, pi] as documented.
  double wrapped = std::remainder(angle_rad, 2.0 * M_PI);
  if (wrapped <= -M_PI) wrapped += 2.0 * M_PI;
  return wrapped;
}

Eigen::Vector3d worldToBody(const Eigen::Vector3d& v_W, double yaw_rad) {
  // Paper eq. 11 prints p_d for both components; the rotation by -psi about z is meant.
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return Eigen::Vector3d(c * v_W.x() + s * v_W.y(), -s * v_W.x() + c * v_W.y(), v_W.z());
}

Eigen::Vector3d bodyToWorld(const Eigen::Vector3d& v_B, double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return Eigen::Vector3d(c * v_B.x() - s * v_B.y(), s * v_B.x() + c * v_B.y(), v_B.z());
}

Eigen::Vector3d saturate(const Eigen::Vector3d& v, double max_norm) {
  requireNonNegative("max_norm", max_norm);
  const double norm = v.norm();
  if (norm <= max_norm) return v;
  return v * (max_norm / norm);
}

Eigen::Vector3d saturateHorizontal(const Eigen::Vector3d& v, double max_norm) {
  requireNonNegative("max_norm", max_norm);
  const double norm = v.head<2>().norm();
  if (norm <= max_norm) return v;
  Eigen::Vector3d out = v;
  out.head<2>() *= max_norm / norm;
  return out;
}

double saturate(double value, double limit) {
  requireNonNegative("limit", limit);
  if (value > limit) return limit;
  if (value < -limit) return -limit;
  return value;
}

}  // namespace pf_tracker
