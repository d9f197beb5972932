// Geofence: an axis-aligned box in the world frame that a drone's commanded motion never leaves.
//
// Two layers, both applied by the controller to every computed command:
//  1. the goal (tracking goal or hover hold point) is clamped inside the box shrunk by goal_margin_m;
//  2. the desired world velocity is limited per axis so that the speed toward a wall is at most
//     brake_gain_per_s * (distance to the wall - stop_margin_m): the drone can approach a wall only
//     exponentially and stops stop_margin_m short of it; outside that band (or outside the box) the
//     outward component is removed and an inward component pushes it back.
#pragma once

#include <Eigen/Core>

namespace pf_tracker {

struct GeofenceConfig {
  Eigen::Vector3d min_W = Eigen::Vector3d(-5.0, -5.0, 0.0);  ///< box corner, world frame [m]
  Eigen::Vector3d max_W = Eigen::Vector3d(5.0, 5.0, 3.0);    ///< box corner, world frame [m]
  double goal_margin_m = 0.5;    ///< goals are kept at least this far inside every wall [m]
  double stop_margin_m = 0.25;   ///< outward speed reaches zero this far inside a wall [m]
  double brake_gain_per_s = 1.5; ///< allowed outward speed per metre of room left [1/s]

  /// Throws std::invalid_argument naming the bad field: non-finite values, min >= max on an axis,
  /// negative margins, margins that leave no room (2 * goal_margin_m >= box size), non-positive gain.
  void validate() const;
};

class Geofence {
 public:
  /// Throws std::invalid_argument when config is invalid.
  explicit Geofence(const GeofenceConfig& config = GeofenceConfig());

  const GeofenceConfig& config() const { return config_; }

  /// True when position_W is inside the box (walls included).
  bool contains(const Eigen::Vector3d& position_W) const;

  /// The goal moved into the box shrunk by goal_margin_m (unchanged when already inside).
  Eigen::Vector3d clampGoal(const Eigen::Vector3d& goal_W) const;

  /// Desired velocity [m/s] with each axis's outward component limited as described above.
  /// `limited` (optional) is set when any component was changed.
  Eigen::Vector3d limitVelocity(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                                bool* limited = nullptr) const;

  /// Distance from position_W to the nearest wall [m]: positive inside, negative outside.
  double wallDistance(const Eigen::Vector3d& position_W) const;

 private:
  GeofenceConfig config_;
};

}  // namespace pf_tracker
