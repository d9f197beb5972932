// The preferred bearing on the standoff ring (issue 12): the ring around the target is a curve of
// equilibria of the field, so a trim or a steady wind walks the drone around the person; the field's
// restoring term (FieldConfig::ring_restoring_gain) pulls it back toward this bearing.
// Pure C++ + Eigen, no ROS.
#pragma once

#include <Eigen/Core>

#include <limits>

namespace pf_tracker {

/// Which bearing to hold, per drone. The operator's bearing when one is set; otherwise the bearing at
/// which the drone first reached the ring after entering TRACK (not the entry bearing: a drone that
/// went round an obstacle arrives elsewhere, and pulling it back would push it into the obstacle),
/// re-taken while the target walks (the term is faded out then anyway), so it is where the person stopped.
class RingAnchor {
 public:
  /// operator_bearing_rad: NaN for none.
  explicit RingAnchor(double operator_bearing_rad = std::numeric_limits<double>::quiet_NaN())
      : operator_bearing_rad_(operator_bearing_rad) {}

  /// One step: drone and target positions (world), the target's velocity, the standoff radius.
  /// Returns the preferred bearing (CCW from +x, from the target) or NaN while there is none yet.
  double update(const Eigen::Vector3d& drone_W, const Eigen::Vector3d& target_W, const Eigen::Vector3d& target_velocity_W,
                double standoff_radius_m, double walking_speed_mps);
  /// Entering TRACK (or leaving it): forget the bearing.
  void reset() { bearing_rad_ = std::numeric_limits<double>::quiet_NaN(); }
  double bearing() const { return bearing_rad_; }

  /// Within this of the standoff distance counts as on the ring [m].
  static constexpr double kOnRing_m = 0.1;

 private:
  double operator_bearing_rad_;
  double bearing_rad_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace pf_tracker
