#include "pf_tracker/core/control/ring_anchor.hpp"

#include <cmath>

namespace pf_tracker {

double RingAnchor::update(const Eigen::Vector3d& drone_W, const Eigen::Vector3d& target_W,
                          const Eigen::Vector3d& target_velocity_W, double standoff_radius_m, double walking_speed_mps) {
  if (!std::isnan(operator_bearing_rad_)) return operator_bearing_rad_;
  const Eigen::Vector2d from_target = (drone_W - target_W).head<2>();
  const double distance = from_target.norm();
  if (!from_target.allFinite() || distance < 1e-3) return bearing_rad_;
  const double bearing = std::atan2(from_target.y(), from_target.x());
  const bool walking = target_velocity_W.head<2>().norm() >= walking_speed_mps;
  const bool on_ring = std::abs(distance - standoff_radius_m) <= kOnRing_m;
  if (walking || (std::isnan(bearing_rad_) && on_ring)) bearing_rad_ = bearing;
  return bearing_rad_;
}

}  // namespace pf_tracker
