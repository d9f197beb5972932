// The controller of one drone, without ROS: mission mode machine + potential field + geofence +
// command mapping. The ControllerNodelet only converts messages into the set*() calls and publishes
// what step() returns.
//
// Time: every call carries now_s / stamp_s on one monotonic clock chosen by the caller (the nodelet
// uses ROS time; the stamps of odometry are the mocap sample stamps).
//
// Safety contract of step():
//  - the drone's own hover (all-zero command, hold_reason says why) only when it cannot be steered:
//    not HOVER/TRACK, own state stale or not finite, obstacles never received or older than
//    obstacles_hover_after_s, or a rejected input (an exception from the field, the filter or the
//    mapping: never a command computed from that input);
//  - avoidance never switches off while flying: a stale target (TRACK), stale navdata or an obstacle
//    list older than obstacles_stale_after_s give a HOLD THAT STILL AVOIDS (degraded_reason says why):
//    the field holds the last goal (TRACK) or the hold point, and the safety filter still has the last
//    word, with the obstacle list's age in its reaction time;
//  - every computed command passes the one arbiter (arbitrate(), order below) whose last stage is the
//    safety filter (core/safety): the goal clamped inside the geofence, the geofence faces, map
//    obstacles, people and other drones decided in one QP.
#pragma once

#include "pf_tracker/core/control/command_mapping.hpp"
#include "pf_tracker/core/control/controller_geofence.hpp"
#include "pf_tracker/core/control/field_config.hpp"
#include "pf_tracker/core/control/mission_modes.hpp"
#include "pf_tracker/core/control/odometry_crosscheck.hpp"
#include "pf_tracker/core/control/potential_field.hpp"
#include "pf_tracker/core/control/ring_anchor.hpp"
#include "pf_tracker/core/ident/identification_maneuver.hpp"
#include "pf_tracker/core/safety/safety_filter.hpp"

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace pf_tracker {

struct ControllerConfig {
  /// The drone's name (its mocap body): peers' ids are "body:<name>"; the pair's split of the closing
  /// budget (SafetyConfig.peer_priority_bias) compares the two names.
  std::string name;
  FieldConfig field;
  MappingConfig mapping;
  GeofenceConfig geofence;
  MissionConfig mission;
  double own_stale_after_s = 0.2;        ///< own odometry older than this -> own hover [s]
  double target_stale_after_s = 0.3;     ///< target odometry older than this -> own hover in TRACK [s]
  double navdata_stale_after_s = 0.5;    ///< navdata older than this -> link lost [s]
  double obstacles_stale_after_s = 0.3;  ///< obstacle list older than this -> hold that avoids [s]
  /// Obstacle list older than this -> own hover (the last list, aged, is trusted until then) [s].
  double obstacles_hover_after_s = 0.8;
  bool require_obstacles = true;         ///< false: fly without an obstacle map (no repulsion at all)
  /// TRACK safety: the horizontal closing speed toward the target is limited to
  /// target_keepout_gain_per_s * (distance - target_keepout_m), so the drone backs off when the target
  /// walks at it faster than the field alone reacts (a velocity barrier, like the geofence's) [m].
  double target_keepout_m = 0.7;
  double target_keepout_gain_per_s = 2.0;  ///< [1/s]
  /// A formation slot (setSlot) older than this in TRACK -> hold that avoids at the last goal [s].
  double slot_stale_after_s = 0.3;
  /// Own state lost in flight: before handing over to the firmware hover (which brakes only as
  /// dv/dt = -2 v: 0.5 m from 1 m/s), brake at full tilt on the drone's own navdata velocity (fresh,
  /// from its optical flow; never the stale mocap): fractions -v_B / navdata_brake_full_tilt_mps,
  /// until the speed is below navdata_brake_until_mps once, or the navdata velocity is older than
  /// navdata_brake_max_age_s. false: the all-zero command at once.
  bool navdata_brake = true;
  double navdata_brake_full_tilt_mps = 0.5;  ///< [m/s]
  double navdata_brake_until_mps = 0.15;     ///< [m/s]
  double navdata_brake_max_age_s = 0.1;      ///< [s]
  /// Failsafe ladder: the safety filter infeasible without a break for this long in TRACK -> a hold
  /// at the drone's position that still avoids (degraded_reason and failsafe say so): the attraction
  /// stops pushing into a conflict the filter cannot resolve. Tracking resumes once the filter has
  /// been feasible for infeasible_release_after_s. Not the firmware hover: that would stop avoiding [s].
  double infeasible_hold_after_s = 1.0;
  double infeasible_release_after_s = 1.0;  ///< [s]
  /// A waypoint (navigation carrot) older than this is ignored: the field goes straight for the goal [s].
  double waypoint_stale_after_s = 1.0;
  /// TRACK: the bearing from the target at which the drone is held on the standoff ring (world frame,
  /// CCW from +x) [rad]; NaN: the bearing at which it first reached the ring in TRACK (RingAnchor,
  /// FieldConfig::ring_restoring_gain).
  double preferred_bearing_rad = std::numeric_limits<double>::quiet_NaN();
  /// The mocap own state checked against the navdata velocity (a fresh but wrong pose: stuck, jump,
  /// axis flip); once it trips, the own state is invalid until the drone is on the ground.
  OdometryCrosscheckConfig odometry_crosscheck;
  /// After takeoff, fly the identification manoeuvre around the hover point (IdentificationManeuver)
  /// until the identifier is confident, then hold the hover point: the first TRACK then flies on the
  /// airframe's own constants (issue 12). Only with the `model` mapping and identify on. Any HOVER,
  /// TRACK or LAND request ends it (TRACK is not refused: it then starts on the constants known so far).
  bool identify_after_takeoff = true;
  IdentificationManeuverConfig maneuver;
  /// When the identification flight ends confident on an airframe too weak for the nominal full-tilt
  /// acceleration, ask the driver for the firmware tilt limit that restores it
  /// (tiltLimitForNominalAuthority of the identified model; at most 0.52 rad) if it is more than
  /// if it gives more than tilt_limit_min_gain more full-tilt acceleration (tiltLimitRaiseWorthwhile; issue 12: experiment 3 then met its goal in 216 of
  /// 216 goal-domain runs, against 196). Meanwhile the drone holds in the firmware's own hover: no
  /// tilt is commanded while the fraction's scale is in doubt. The new limit is used from the moment
  /// the driver confirms it (tiltLimitConfirmed, read back from the drone); without a confirmation
  /// within tilt_limit_timeout_s the drone keeps holding, and says so ("land").
  bool auto_tilt_limit = true;
  // 7 %: from 0.21 rad an authority below 0.935 asks (as the 0.015 rad step did); identified products are
  // within 3 % on the core loop and ~5 % on a loaded machine's full stack
  double tilt_limit_min_gain = 0.07;
  double tilt_limit_timeout_s = 5.0;
  /// The last-stage filter. Its geofence, speed limit and vertical speed limit are filled from
  /// `geofence`, `field.speed_limit_mps` and `mapping.limits` (effectiveSafetyConfig()).
  SafetyConfig safety;

  /// Validates every part; throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// A formation slot as the controller's reference (core/fleet computes it): in TRACK the field
/// attracts to the slot and matches its velocity, instead of the standoff point; the drone still faces
/// the target, the keep-out and the safety filter still act.
struct SlotReference {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
};

/// Everything one control step produced (the content of pf_tracker/ControllerState).
struct ControlStep {
  double stamp_s = 0.0;
  MissionMode mode = MissionMode::Landed;
  Transition transition;            ///< automatic transition made in this step (changed=false if none)
  bool own_state_ok = false;
  bool target_ok = false;
  bool navdata_ok = false;
  std::string hold_reason;          ///< why the drone is not steered by the field ("" when computed)
  /// The own state is lost and the command is the navdata brake (not all zero; hold_reason says so).
  bool navdata_brake = false;
  std::string degraded_reason;      ///< computed, but holding with avoidance because of this ("" if not)
  bool computed = false;            ///< the field ran and the command below came from it
  FieldOutput field;                ///< field terms (zero when not computed); goal_W = what it attracts to
  /// TRACK: the standoff goal (the navigation function plans toward it) [m]; valid when computed.
  Eigen::Vector3d navigation_goal_W = Eigen::Vector3d::Zero();
  bool following_waypoint = false;  ///< the field attracted to the navigation carrot, not the goal
  bool following_slot = false;      ///< TRACK: the goal was the formation slot (setSlot), not the standoff point
  bool geofence_limited = false;    ///< the geofence changed the goal or the velocity
  bool keepout_limited = false;     ///< the target keep-out barrier changed the velocity
  Eigen::Vector3d v_desired_W = Eigen::Vector3d::Zero();  ///< field + keep-out (+ geofence), before the filter
  SafetyDecision safety;            ///< the filter's decision (status, worst row); v_safe_W is flown
  MappingOutput mapping;            ///< the command (all zero when hold_reason is set)
  /// HOVER: the identification manoeuvre is being flown, or the tilt-limit change it asked for is pending
  bool identifying = false;
  /// The manoeuvre of this flight ended with a confident estimate (false: not flown, under way,
  /// interrupted, or it gave up at maneuver.max_duration_s).
  bool identification_done = false;
  /// A firmware tilt limit to ask the driver for, in this step only (NaN: none; auto_tilt_limit) [rad].
  double tilt_limit_request_rad = std::numeric_limits<double>::quiet_NaN();
  double tilt_limit_rad = 0.0;  ///< the tilt limit the mapping uses now [rad]
  /// The field's position gain and approach deceleration in this step (PotentialField::lambda1,
  /// approachAccel: lowered on a slow loop, scaled by the authority) [1/s], [m/s^2]; 0 when not computed.
  double field_lambda1_per_s = 0.0;
  double field_approach_accel_mps2 = 0.0;
  double battery_percent = -1.0;
};

/// The target keep-out barrier: velocity_W with its horizontal closing speed toward the target (relative
/// to the target's velocity) limited to gain * (distance - keepout). Inside the keep-out the limit is
/// negative, i.e. the drone must move away. `limited` (optional) is set when it acted.
/// With reaction_time_s and decel_mps2 both > 0 the limit is also at most the closing speed the drone
/// can still brake from before the keep-out (maxClosingSpeed, the safety filter's barrier): in HOVER
/// nothing else plans around the drone's own target, and a person walking at it at 1 m/s while it flew
/// its identification manoeuvre toward them came to 0.21 m with the linear limit alone.
Eigen::Vector3d limitTargetApproach(const Eigen::Vector3d& drone_position_W, const Eigen::Vector3d& velocity_W,
                                    const Eigen::Vector3d& target_position_W,
                                    const Eigen::Vector3d& target_velocity_W, double keepout_m, double gain_per_s,
                                    bool* limited = nullptr, double reaction_time_s = 0.0, double decel_mps2 = 0.0);

/// The safety config the controller runs: config.safety with the geofence box and stop margin,
/// the field's speed limit and the drone's vertical speed limit filled in.
SafetyConfig effectiveSafetyConfig(const ControllerConfig& config);

/// Converts the obstacle list (age_s old) into the filter's hazards for the drone own_name.
std::vector<SafetyHazard> hazardsFrom(const std::vector<ObstacleSample>& obstacles, double age_s,
                                      const std::string& own_name = "", double peer_priority_bias = 0.0);

class ControllerCore {
 public:
  /// Throws std::invalid_argument when config is invalid.
  explicit ControllerCore(const ControllerConfig& config);

  // ---- inputs (each validated at use: a NaN state is reported as "... not finite") ----
  void setOwnState(const DroneState& drone, double stamp_s);
  void setTarget(const TargetState& target, double stamp_s);
  void setObstacles(const std::vector<ObstacleSample>& obstacles, double stamp_s);
  /// The navigation function's carrot for the current goal (SAFETY.md section 4), stamped when it
  /// was computed. direct = the straight line to the goal is clear (the field then goes for the goal).
  void setWaypoint(const Eigen::Vector3d& carrot_W, bool direct, double stamp_s);
  /// The formation slot to follow in TRACK (stamped when computed). Once set, TRACK follows the slot;
  /// a slot older than slot_stale_after_s gives a hold that avoids ("formation slot stale ...").
  void setSlot(const SlotReference& slot, double stamp_s);
  /// Back to the standoff point (the drone left its formation).
  void clearSlot() { have_slot_ = false; }
  bool hasSlot() const { return have_slot_; }
  /// battery_percent < 0 means unknown.
  void setNavdata(double battery_percent, FlightState flight, double stamp_s);
  /// The navdata's body-frame horizontal velocity (x forward, y left) [m/s], for the odometry cross-check.
  void setNavdataVelocity(const Eigen::Vector2d& velocity_B, double stamp_s);

  /// Operator request (service). Entering HOVER fixes the hold point at the current position.
  Transition request(ModeRequest request, double now_s);
  /// What request() would answer now, without changing anything (the fleet's two-phase mode change
  /// asks every drone first with the very rules request() applies).
  Transition check(ModeRequest request, double now_s) const;

  /// Runs the automatic transitions and computes the command at now_s (see the safety contract).
  /// compute=false (watchdog): transitions and hold reason only; when nothing holds, no command is
  /// produced (computed=false, hold_reason "") and the caller publishes nothing.
  ControlStep step(double now_s, bool compute = true);

  /// Replaces gains and mapping at run time (dynamic_reconfigure). Throws std::invalid_argument
  /// naming the bad field and keeps the old configuration when the new one is invalid.
  void reconfigure(const FieldConfig& field, const MappingConfig& mapping);
  /// The driver read this firmware tilt limit back from the drone [rad]. When it is the one requested
  /// (ControlStep::tilt_limit_request_rad, within 1e-3 rad), the mapping uses it from now on (the
  /// identified model is kept) and the hold ends. Any other value changes nothing.
  void tiltLimitConfirmed(double euler_angle_max_rad);

  MissionMode mode() const { return machine_.mode(); }
  /// The failsafe in force after step s, for the fleet to see (ControllerState.failsafe, /fleet/state):
  /// "land: <why>" after an automatic LANDING or EMERGENCY (kept until the next accepted TAKEOFF),
  /// "hover: <why>" while the drone is in its own hover in flight, "hold: <why>" while it holds with
  /// avoidance, "safety: infeasible" when the filter found no command that meets every row; "" if none.
  std::string failsafe(const ControlStep& s) const;
  const std::string& lastRefusal() const { return machine_.lastRefusal(); }
  const ControllerConfig& config() const { return config_; }
  /// The HOVER hold point (valid once HOVER has been entered with a fresh own state).
  bool holdPoint(Eigen::Vector3d* point_W, double* yaw_rad) const;

 private:
  enum class TiltChange { None, Pending, Failed };
  MissionInputs inputs(double now_s) const;
  /// Starts a tilt-limit change after a confident identification flight when it is wanted.
  void maybeRequestTiltLimit(double now_s, ControlStep* out);
  bool identifyAfterTakeoff() const;
  void captureHoldPoint(const MissionInputs& in);
  /// The one safety arbiter: every constraint on the final command, in this order:
  ///  1. the field (its goal already clamped inside the geofence by step()),
  ///  2. TRACK: the target keep-out barrier (commanded and measured velocity),
  ///  3. only when the filter is disabled: the geofence velocity limiter,
  ///  4. the safety filter: map obstacles, people and moving bodies, other drones, the geofence faces
  ///     and the speed polygon in one QP (the last word; its decision goes into `out`).
  /// Returns the world velocity to fly. Throws std::invalid_argument on bad obstacle data.
  Eigen::Vector3d arbitrate(const FieldOutput& f, bool tracking, double obstacle_age_s,
                            const std::vector<ObstacleSample>& obstacles, ControlStep* out);

  ControllerConfig config_;
  TiltChange tilt_change_ = TiltChange::None;
  double tilt_wanted_rad_ = 0.0, tilt_requested_s_ = 0.0;
  bool tilt_checked_ = true;  // this flight's identification has been looked at (false from takeoff)
  MissionMachine machine_;
  std::unique_ptr<PotentialField> field_;
  std::unique_ptr<CommandMapper> mapper_;
  Geofence geofence_;
  std::unique_ptr<SafetyFilter> safety_;
  EscapeLatch escape_latch_;
  OdometryCrosscheck crosscheck_;
  bool have_navdata_velocity_ = false;
  Eigen::Vector2d navdata_velocity_B_ = Eigen::Vector2d::Zero();
  double navdata_velocity_stamp_s_ = 0.0;
  bool brake_done_ = false;  // this loss's brake has brought the speed down (the firmware hovers now)
  bool have_waypoint_ = false, waypoint_direct_ = true;
  Eigen::Vector3d waypoint_W_ = Eigen::Vector3d::Zero();
  double waypoint_stamp_s_ = 0.0;
  bool have_slot_ = false;
  SlotReference slot_;
  double slot_stamp_s_ = 0.0;
  bool goal_valid_ = false;          // last TRACK goal, held when the target goes stale
  Eigen::Vector3d last_goal_W_ = Eigen::Vector3d::Zero();
  double last_goal_yaw_rad_ = 0.0;

  bool have_own_ = false, have_target_ = false, have_obstacles_ = false, have_navdata_ = false;
  DroneState own_;
  double own_stamp_s_ = 0.0;
  TargetState target_;
  double target_stamp_s_ = 0.0;
  std::vector<ObstacleSample> obstacles_;
  double obstacles_stamp_s_ = 0.0;
  double battery_percent_ = -1.0;
  FlightState flight_ = FlightState::Unknown;
  double navdata_stamp_s_ = 0.0;

  std::string failsafe_cause_;  // automatic LANDING/EMERGENCY reason, until the next accepted TAKEOFF
  double infeasible_since_s_ = -1.0;  // the filter has been infeasible since then (-1: it is not)
  double feasible_since_s_ = -1.0;    // ... feasible since then (-1: it is not)
  bool infeasible_hold_ = false;      // TRACK suspended into a hold that avoids (the ladder's rung)
  Eigen::Vector3d infeasible_hold_W_ = Eigen::Vector3d::Zero();
  bool hold_valid_ = false;
  Eigen::Vector3d hold_point_W_ = Eigen::Vector3d::Zero();
  double hold_yaw_rad_ = 0.0;
  bool was_holding_ = true;  // the mapper's memory is reset when a computed stream (re)starts
  // The field's goal of the last computed step: the way the approach profile brakes on (trim share).
  Eigen::Vector3d last_field_goal_W_ = Eigen::Vector3d::Zero();
  bool have_field_goal_ = false;
  MissionMode last_mode_ = MissionMode::Landed;  // a change resets the mapper's bias estimate
  RingAnchor ring_anchor_;  // the preferred bearing on the standoff ring in TRACK
  IdentificationManeuver maneuver_;  // the identification flight after takeoff
};

}  // namespace pf_tracker
