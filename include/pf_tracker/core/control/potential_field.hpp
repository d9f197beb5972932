// The potential-field control law of the paper, with the corrections of DESIGN.md section 4.
// Pure C++ + Eigen, no ROS. All vectors are in the world frame (suffix _W, ENU, z up), SI units.
#pragma once

#include "pf_tracker/core/control/field_config.hpp"

#include <Eigen/Core>

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace pf_tracker {

/// The drone as the field sees it (from motion capture).
struct DroneState {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< q_d [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< p_d [m/s]
  double yaw_rad = 0.0;                                  ///< psi_d, CCW from world +x [rad]
};

/// The tracked target.
struct TargetState {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< q_t [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< p_t [m/s]
  /// Bearing from the target at which this drone prefers to sit on the standoff ring (world frame,
  /// CCW from +x) [rad]; NaN: none (the ring is then a curve of equilibria). See
  /// FieldConfig::ring_restoring_gain.
  double preferred_bearing_rad = std::numeric_limits<double>::quiet_NaN();
};

/// What an obstacle is, for the safety filter (the field treats every kind alike).
enum class ObstacleKind {
  Static,  ///< map: octomap, primitives
  Body,    ///< person or moving body: non-cooperative
  Drone,   ///< another drone of the fleet (runs the same filter): downwash ellipsoid, shared duty
};

/// One obstacle as seen from the drone's hull (pf_tracker/Obstacle message without ROS).
struct ObstacleSample {
  std::string id;                                             ///< stable id (display, escape latch)
  ObstacleKind kind = ObstacleKind::Static;
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();         ///< Drone: the other drone's centre [m]
  double clearance_m = 0.0;                                   ///< hull-to-surface distance [m]
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitX();        ///< unit, from obstacle toward drone
  Eigen::Vector3d nearest_point_W = Eigen::Vector3d::Zero();  ///< nearest surface point [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();       ///< p_o [m/s]
};

/// One obstacle's contribution, for display and metrics.
struct RepulsiveTerm {
  std::string id;
  double clearance_m = 0.0;                                  ///< as given [m]
  double field_distance_m = 0.0;                             ///< d = clearance - margin, clamped [m]
  bool active = false;                                       ///< d < influence distance
  Eigen::Vector3d v_position_W = Eigen::Vector3d::Zero();    ///< eta1 / d^3 * n [m/s]
  Eigen::Vector3d v_velocity_W = Eigen::Vector3d::Zero();    ///< eta2 * closing speed * n [m/s]
  Eigen::Vector3d v_escape_W = Eigen::Vector3d::Zero();      ///< tangential escape [m/s]
  int escape_side = 0;  ///< +1 counter-clockwise (seen from above), -1 clockwise, 0 no escape
};

/// The escape side chosen per obstacle id, kept while that obstacle blocks the way (so the side is not
/// chosen anew every tick: the broad-wall oscillation). Owned by the caller (one per drone).
struct EscapeLatch {
  std::vector<std::pair<std::string, int>> side;  ///< (obstacle id, +1/-1)
  int find(const std::string& id) const;
  void set(const std::string& id, int s);
  void clearExcept(const std::vector<std::string>& keep_ids);
};

/// Everything the field computed in one call.
struct FieldOutput {
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();                 ///< q_g [m]
  Eigen::Vector3d error_W = Eigen::Vector3d::Zero();                ///< e = q_g - q_d [m]
  Eigen::Vector3d v_attractive_position_W = Eigen::Vector3d::Zero();  ///< -grad_q U_att,pos [m/s]
  Eigen::Vector3d v_attractive_velocity_W = Eigen::Vector3d::Zero();  ///< lambda2 (p_t - p_d) [m/s]
  Eigen::Vector3d v_feedforward_W = Eigen::Vector3d::Zero();        ///< p_t (horizontal) [m/s]
  Eigen::Vector3d v_attractive_W = Eigen::Vector3d::Zero();         ///< sum of the three above [m/s]
  std::vector<RepulsiveTerm> repulsive;                             ///< one per input obstacle, same order
  Eigen::Vector3d v_repulsive_W = Eigen::Vector3d::Zero();          ///< sum of position+velocity terms
  Eigen::Vector3d v_escape_W = Eigen::Vector3d::Zero();             ///< sum of escape terms [m/s]
  Eigen::Vector3d v_unsaturated_W = Eigen::Vector3d::Zero();        ///< att + rep + escape [m/s]
  Eigen::Vector3d v_command_W = Eigen::Vector3d::Zero();            ///< saturated to speed_limit [m/s]
  bool saturated = false;                                           ///< the speed limit acted
  double yaw_reference_rad = 0.0;      ///< heading to face (the target, or the hold yaw) [rad]
  double yaw_error_rad = 0.0;          ///< wrap(yaw_reference - yaw), in (-pi, pi] [rad]
  double yaw_rate_command_radps = 0.0; ///< CCW positive, limited to yaw_rate_limit [rad/s]
  double nearest_clearance_m = 0.0;    ///< smallest clearance_m of the inputs; +inf if none [m]
};

/// The control law. Stateless and const: one instance may serve many drones and threads.
/// Every public function validates its inputs and throws std::invalid_argument naming the bad field
/// (e.g. "drone.position_W.y must be finite, got nan", "obstacles[2].normal_W must be a unit vector").
class PotentialField {
 public:
  /// Throws std::invalid_argument (from FieldConfig::validate) on a bad configuration.
  explicit PotentialField(const FieldConfig& config);

  const FieldConfig& config() const { return config_; }

  /// The airframe's horizontal authority relative to the one approach_accel_mps2 is tuned for: the
  /// identified c1 c2 over the nominal c1 c2 (CommandMapper::authorityRatio), > 0. With
  /// approach_scales_with_authority the approach profile plans with approach_accel_mps2 x min(1, ratio):
  /// a weaker airframe brakes less hard, a stronger one no harder than tuned. 1 until set. Throws
  /// std::invalid_argument (and keeps the last one) when not finite and positive.
  void setAuthority(double ratio);
  double authority() const { return authority_; }
  /// The loop's delay: the latency plus the tilt lag of the model the mapping flies [s] (0 until set;
  /// FieldConfig::lambda1_lagged_per_s). Throws std::invalid_argument (and keeps the last one) when
  /// not finite and >= 0.
  void setLoopDelay(double delay_s);
  /// The position gain in use now [1/s]: lambda1_per_s, lowered on a slow loop (FieldConfig).
  double lambda1() const;
  /// The deceleration the approach profile plans with now [m/s^2] (0: no profile).
  double approachAccel() const;

  /// TRACK: follow the target at the standoff radius (horizontal), at the tracking altitude, facing it.
  /// latch (optional): escape sides per obstacle, read and updated.
  FieldOutput track(const DroneState& drone, const TargetState& target,
                    const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch = nullptr) const;

  /// FORMATION: follow a moving reference (a formation slot) instead of the standoff point: the
  /// attraction pulls to reference_position_W, the velocity term and the feed-forward use the
  /// reference's velocity (its z ignored: the slot height is held), and the drone faces face_point_W
  /// (the target). Throws std::invalid_argument on non-finite input.
  FieldOutput follow(const DroneState& drone, const Eigen::Vector3d& reference_position_W,
                     const Eigen::Vector3d& reference_velocity_W, const Eigen::Vector3d& face_point_W,
                     const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch = nullptr) const;

  /// HOVER (and any fixed point): hold hold_point_W exactly (no standoff, target velocity zero) and
  /// turn to hold_yaw_rad. Obstacles still repel.
  FieldOutput hold(const DroneState& drone, const Eigen::Vector3d& hold_point_W, double hold_yaw_rad,
                   const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch = nullptr) const;

  // ---- the pieces, exposed so tests can check velocity == -gradient of the potential ----

  /// Goal with standoff: q_t + r_s * u, u = horizontal unit vector from target to drone, z = tracking
  /// altitude. If the drone is (within 1 mm) straight above the target, u = -(cos yaw, sin yaw): the
  /// goal is placed behind the drone so that it keeps facing the target.
  Eigen::Vector3d standoffGoal(const Eigen::Vector3d& drone_position_W, double drone_yaw_rad,
                               const Eigen::Vector3d& target_position_W) const;

  /// U_att,pos [m^2/s] as a function of |e| = distance to the goal [m]: the integral of the speed
  /// profile phi(s) = min(lambda1 s, sqrt(2 a s), v_max), so that -grad_q U = phi(|e|) e/|e|.
  /// (Near the goal it is the paper's 1/2 lambda1 |e|^2.)
  double attractivePotential(double goal_distance_m) const;
  /// -grad_q U_att,pos for a goal error e [m/s].
  Eigen::Vector3d attractivePositionVelocity(const Eigen::Vector3d& error_W) const;
  /// U_att,vel = 1/2 lambda2 |p_d - p_t|^2 [m^2/s^2 scaled] and its descent lambda2 (p_t - p_d).
  double attractiveVelocityPotential(const Eigen::Vector3d& drone_velocity_W,
                                     const Eigen::Vector3d& target_velocity_W) const;
  Eigen::Vector3d attractiveVelocityVelocity(const Eigen::Vector3d& drone_velocity_W,
                                             const Eigen::Vector3d& target_velocity_W) const;

  /// U_rep,pos(d) = 1/2 eta1 (1/d^2 - 1/d0^2) for d < d0, else 0, with d = clearance - margin
  /// (below the knee it continues so that its slope stays the repulsion, see repulsivePositionSpeed).
  /// Its descent along the clearance is repulsivePositionSpeed.
  double repulsivePositionPotential(double clearance_m) const;
  /// eta1 / d^3 for d < d0, else 0 [m/s]: the speed of the position term along the normal. Below the
  /// knee (repulsionKnee_m) it grows linearly at repulsion_stiffness_max_per_s, or stays constant
  /// when no stiffness limit is set (the min_clearance_m clamp).
  double repulsivePositionSpeed(double clearance_m) const;
  /// d below which the paper's eta1 / d^3 is replaced: min_clearance_m, or where its slope reaches
  /// repulsion_stiffness_max_per_s if that is farther out [m].
  double repulsionKnee_m() const;
  /// U_rep,vel = 1/2 eta2 max(0, -(p_d - p_o).n)^2 (paper eq. 8 corrected; zero when moving away).
  double repulsiveVelocityPotential(const Eigen::Vector3d& relative_velocity_W,
                                    const Eigen::Vector3d& normal_W) const;
  /// -grad_{p_d} of it: eta2 * max(0, -(p_d - p_o).n) * n [m/s].
  Eigen::Vector3d repulsiveVelocityVelocity(const Eigen::Vector3d& relative_velocity_W,
                                            const Eigen::Vector3d& normal_W) const;

  /// One obstacle's terms for a drone whose goal error is error_W (the escape side is chosen from it:
  /// the tangent that leads toward the goal; LEFT, i.e. counter-clockwise seen from above, when the
  /// obstacle lies on the line within collinear_tolerance; latched_side != 0 forces that side).
  /// The escape's speed is at most escape_limit_mps (compose() passes the attraction speed).
  /// Inputs are not validated here.
  RepulsiveTerm repulsion(const DroneState& drone, const ObstacleSample& obstacle, const Eigen::Vector3d& error_W,
                          int latched_side = 0,
                          double escape_limit_mps = std::numeric_limits<double>::infinity()) const;

 private:
  /// A stiffness limit is set and its knee lies beyond min_clearance_m.
  bool repulsionStiffnessCapped() const;
  FieldOutput compose(const DroneState& drone, const Eigen::Vector3d& goal_W,
                      const Eigen::Vector3d& target_velocity_W, double yaw_reference_rad,
                      const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch) const;

  FieldConfig config_;
  double authority_ = 1.0;
  double loop_delay_s_ = 0.0;
};

}  // namespace pf_tracker
