// The last-stage safety filter (SAFETY.md sections 2-3): the commanded world velocity is replaced by
// the nearest one (least squares) that satisfies one velocity-level barrier row per hazard -- map
// obstacles, people and moving bodies, other drones, the geofence faces -- and a speed polygon.
// Pure C++ + Eigen, no ROS. Stateless and const: one instance may serve many drones.
//
// Row for a hazard at hull clearance d with unit normal n (hazard -> drone) and velocity v_o:
//     n . v  >=  n . v_o - c_max(d),
//     c_max(d) = 2 (d - m) / (T + sqrt(T^2 + 2 (d - m) / a))   for d >= m,   -(m - d) / T  for d < m,
// i.e. the closing speed from which the drone still stops before the margin m after reacting for T
// and braking at a. T = reaction_time (command latency, tilt lag and the closed-loop velocity
// response: SAFETY.md trap 1) + the hazard measurement's age; a and T are blended between the
// horizontal and the vertical values by the normal's direction (the AR.Drone's vertical loop is slow).
// Other drones: the downwash ellipsoid (peer_horizontal_m across, peer_vertical_m tall, between
// centres) in its scaled metric, and, when the peer runs the same filter, half of the pair's
// responsibility (Wang, Ames, Egerstedt 2017): u . v_i >= -c_max / 2, without the peer's velocity.
//
// Guarantee and its end: with the drone's velocity following the command within the T it was sized
// for, the hull stays outside every margin. A body that closes faster than the drone can flee makes
// the rows infeasible: the filter then keeps the map and geofence rows hard, minimises the largest
// violation of the body/peer rows (QP relaxation, small_qp.hpp) and reports Infeasible.
#pragma once

#include "pf_tracker/core/safety/small_qp.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pf_tracker {

struct SafetyConfig {
  bool enabled = true;  ///< false: the filter passes the command through (reported as Disabled)
  /// Hull clearance kept from map obstacles, and from people and moving bodies [m].
  double static_margin_m = 0.5;
  double body_margin_m = 0.5;
  /// The downwash ellipsoid between two drones' centres: its horizontal and vertical extent [m]
  /// (centre-to-centre distances at which the ellipsoid metric is zero; they include both hulls).
  double peer_horizontal_m = 0.6;
  double peer_vertical_m = 1.2;
  /// Margin kept outside that ellipsoid, in its horizontal metric [m] (vertically it scales by
  /// peer_vertical_m / peer_horizontal_m).
  double peer_margin_m = 0.2;
  /// Extra distance the barriers plan with beyond each margin above [m]: the velocity loop does not
  /// follow the filtered command exactly (latency, tilt lag, mocap noise), and a drone flown on the
  /// barrier's boundary loses a few centimetres to that. The margins above stay what is guaranteed
  /// and checked; this buffer is what the tracking error may eat (SAFETY.md, trap 1).
  double tracking_buffer_m = 0.05;
  /// Reaction time T of the horizontal barrier [s]: >= e * delay + 4 * tau of the closed-loop
  /// velocity response (SAFETY.md trap 1; 0.6 s on the emulator's model with 100 ms latency).
  double reaction_time_s = 0.7;
  /// Reaction time of the vertical barrier [s] (the AR.Drone's vertical loop: tau_z ~ 0.71 s).
  double vertical_reaction_time_s = 1.5;
  /// Deceleration the barrier plans with, horizontally [m/s^2]: a fraction of c1 c2 sin(tilt max).
  double horizontal_decel_mps2 = 1.5;
  /// When the airframe is known (SafetyAirframe; ControllerCore: the model the mapping flies,
  /// identified or configured), a row plans with min(horizontal_decel_mps2, this fraction of the
  /// acceleration full tilt gives at the speed the escape ends at) [0, 1]: c1 (c2 sin(tilt max) - s),
  /// s = how fast the hazard comes at the drone (0 for the map). 1.5 m/s^2 is 0.70 of the nominal
  /// airframe's 2.15 at 0.21 rad and more than full tilt gives on a weak one (1.05 m/s^2 at drag and
  /// gain -30 %: issue 12); and fleeing a person at 2 m/s the nominal airframe has only 0.99 m/s^2
  /// left. A hazard faster than the drone can flee keeps horizontal_decel_mps2 (horizontalDecel).
  /// 0: always horizontal_decel_mps2.
  double horizontal_decel_fraction = 0.7;
  double vertical_decel_mps2 = 0.7;  ///< [m/s^2]
  /// Speed polygon: |v_horizontal| <= speed_limit_mps (a regular polygon circumscribing that circle,
  /// speed_polygon_sides edges), |v_z| <= vertical_speed_limit_mps [m/s].
  double speed_limit_mps = 2.5;
  double vertical_speed_limit_mps = 0.7;
  int speed_polygon_sides = 12;
  /// Geofence as rows of the same problem: box faces, stop this far inside each face [m].
  bool geofence_enabled = false;
  Eigen::Vector3d geofence_min_W = Eigen::Vector3d(-5.0, -5.0, 0.0);
  Eigen::Vector3d geofence_max_W = Eigen::Vector3d(5.0, 5.0, 3.0);
  double geofence_stop_margin_m = 0.25;
  /// Deadlock tie-break (SAFETY.md trap 3): when the filter has cut the command to less than
  /// stall_fraction of its speed and the wish points within acos(headon_cos) of straight into the
  /// most binding row, the wish gets a right-hand sidestep of sidestep_fraction of its speed. Only
  /// when that row is another drone or a body: static obstacles are the navigation function's.
  double stall_fraction = 0.3;
  double headon_cos = 0.9;
  double sidestep_fraction = 0.6;
  /// Dodge: a body coming at the drone is escaped sideways, off its path, not by running ahead of it
  /// (the least-squares answer to one row flees along the normal, i.e. in front of the body). Within
  /// dodge_range_m of barrier value, the wish gets dodge_gain * (the body's approach speed) * the unit
  /// direction off the body's path (right of its travel when the drone is on it); the rows still
  /// decide. 0 disables it.
  double dodge_gain = 1.0;
  double dodge_range_m = 3.0;
  /// Deadlock tie-break between drones (a symmetric swap of many drones stalls in a ring): the drone
  /// whose name sorts first takes 0.5 - peer_priority_bias of a pair's budget, the other the rest.
  double peer_priority_bias = 0.2;
  /// A measurement older than this is not trusted at all: filter() throws [s].
  double max_measurement_age_s = 1.0;

  /// Throws std::invalid_argument naming the bad field ("SafetyConfig.reaction_time_s must be > 0 ...").
  void validate() const;
};

/// What the filter knows of the airframe it protects: the horizontal model dv/dt = c1 (c2 f - v).
struct SafetyAirframe {
  double drag_per_s = 0.58;           ///< c1 [1/s]
  double full_tilt_speed_mps = 3.71;  ///< c2 sin(tilt max): the terminal speed at full tilt [m/s]
  /// Throws std::invalid_argument naming the field unless both are finite and positive.
  void validate() const;
};

/// One hazard as the filter sees it.
struct SafetyHazard {
  enum class Kind {
    Static,  ///< map obstacle (octomap, primitive): map margin, never relaxed before bodies
    Body,    ///< person or moving body, non-cooperative: full responsibility, relaxable
    Peer,    ///< another drone: ellipsoid metric; half responsibility when cooperative
  };
  std::string id;
  Kind kind = Kind::Static;
  /// Static/Body: hull-to-surface clearance [m] and unit normal from the hazard toward the drone.
  double clearance_m = 0.0;
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitX();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< hazard's velocity [m/s]
  /// Peer: the other drone's centre [m].
  Eigen::Vector3d peer_position_W = Eigen::Vector3d::Zero();
  /// Peer: it runs the same filter on the same data (takes its share); false = full responsibility.
  bool cooperative = true;
  /// Peer, cooperative: this drone's share of the pair's closing budget, in (0, 1); the peer takes
  /// 1 - responsibility (both sides must compute the same split: peerResponsibility()).
  double responsibility = 0.5;
  double age_s = 0.0;  ///< age of the measurement when the command is computed [s]
};

enum class SafetyStatus {
  Disabled,    ///< SafetyConfig.enabled is false
  Ok,          ///< the command satisfied every row unchanged
  Active,      ///< the command was changed to satisfy every row
  Infeasible,  ///< no command satisfies every row: the worst violation was minimised
};
const char* toString(SafetyStatus status);

/// One QP row, for display and metrics.
struct SafetyRow {
  std::string id;                 ///< hazard id, "geofence:+x", "speed"
  SafetyHazard::Kind kind = SafetyHazard::Kind::Static;
  bool hazard = true;             ///< false for geofence and speed rows
  double distance_m = 0.0;        ///< barrier value d - m (ellipsoid metric for peers) [m]
  double max_closing_mps = 0.0;   ///< c_max [m/s]
  QpRow row;                      ///< unit normal and offset as given to the QP
};

struct SafetyDecision {
  SafetyStatus status = SafetyStatus::Ok;
  Eigen::Vector3d v_desired_W = Eigen::Vector3d::Zero();  ///< the command it was given [m/s]
  Eigen::Vector3d v_safe_W = Eigen::Vector3d::Zero();     ///< the command to fly [m/s]
  double relaxation_mps = 0.0;  ///< Infeasible: the largest row violation left [m/s]
  int worst_row = -1;           ///< most binding row (largest multiplier; -1 when none is active)
  std::string worst_id;         ///< its id ("" when none)
  double worst_distance_m = 0.0;  ///< its barrier value d - m [m]
  /// The smallest barrier value d - m over the hazard rows (negative: inside a margin) [m].
  double min_distance_m = 0.0;
  /// The horizontal deceleration the barriers plan with against the map (the largest any row uses) [m/s^2].
  double horizontal_decel_mps2 = 0.0;
  /// The measured velocity already violates a hazard row by more than 0.05 m/s: no command is
  /// guaranteed to recover (SAFETY.md: publish it, brake).
  bool measured_violation = false;
  bool sidestep = false;  ///< the deadlock tie-break acted
  bool dodge = false;     ///< a body's dodge bias was added to the wish
  std::vector<SafetyRow> rows;
};

/// The share of a pair's closing budget that drone own_name takes against peer_name (names compared
/// as strings, so both drones compute the same split): 0.5 -+ bias, 0.5 when the names are equal.
double peerResponsibility(const std::string& own_name, const std::string& peer_name, double bias);

/// c_max(d) of the file comment for barrier value h = d - m [m], reaction time T [s], deceleration a
/// [m/s^2]; h < 0 gives -h / T (open the gap). Throws std::invalid_argument for T <= 0 or a <= 0.
double maxClosingSpeed(double barrier_m, double reaction_time_s, double decel_mps2);

class SafetyFilter {
 public:
  /// Throws std::invalid_argument (SafetyConfig::validate).
  explicit SafetyFilter(const SafetyConfig& config);
  const SafetyConfig& config() const { return config_; }

  /// The rows for a drone at position_W (velocity_W measured) among hazards. Throws
  /// std::invalid_argument naming the hazard for non-finite values, a non-unit normal, an age beyond
  /// max_measurement_age_s, or a peer at the drone's own centre.
  std::vector<SafetyRow> rows(const Eigen::Vector3d& position_W, const std::vector<SafetyHazard>& hazards) const;
  /// The same with the airframe known (see horizontal_decel_fraction); throws std::invalid_argument
  /// also for a bad airframe (SafetyAirframe::validate).
  std::vector<SafetyRow> rows(const Eigen::Vector3d& position_W, const std::vector<SafetyHazard>& hazards,
                              const SafetyAirframe& airframe) const;

  /// The safe command nearest to v_desired_W. Throws like rows() and for non-finite input.
  SafetyDecision filter(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                        const Eigen::Vector3d& v_desired_W, const std::vector<SafetyHazard>& hazards) const;
  /// The same with the airframe known (rows()).
  SafetyDecision filter(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                        const Eigen::Vector3d& v_desired_W, const std::vector<SafetyHazard>& hazards,
                        const SafetyAirframe& airframe) const;
  /// The horizontal deceleration a row plans with on that airframe against a hazard coming at the
  /// drone at approach_mps (<= 0: not coming; the map) [m/s^2]: min(horizontal_decel_mps2,
  /// horizontal_decel_fraction c1 (c2 sin(tilt max) - approach)), at least 0.05 m/s^2; a hazard coming
  /// at least as fast as the drone can flee (min(speed_limit_mps, c2 sin(tilt max))) is beyond the
  /// guarantee and keeps horizontal_decel_mps2 (the row stays feasible far away and the dodge acts).
  double horizontalDecel(const SafetyAirframe& airframe, double approach_mps) const;

 private:
  // airframe null: every row plans with horizontal_decel_mps2
  std::vector<SafetyRow> rowsWith(const Eigen::Vector3d& position_W, const std::vector<SafetyHazard>& hazards,
                                  const SafetyAirframe* airframe) const;
  SafetyDecision filterWith(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                            const Eigen::Vector3d& v_desired_W, const std::vector<SafetyHazard>& hazards,
                            const SafetyAirframe* airframe) const;

  SafetyConfig config_;
  std::vector<SafetyRow> fixed_rows_;  // speed polygon (position independent)
};

}  // namespace pf_tracker
