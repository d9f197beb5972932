// Core-only closed loop: DroneDynamics + PotentialField + CommandMapper with a command latency and
// a fixed control rate, on the paper's experiments 1 and 2. No ROS, no network: used by the unit tests
// and by pf_demo_core. (The full stack, with emulator, mocap and driver, is measured elsewhere.)
#pragma once

#include "pf_tracker/core/control/command_mapping.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"
#include "pf_tracker/core/control/field_config.hpp"
#include "pf_tracker/core/control/potential_field.hpp"
#include "pf_tracker/core/ident/identification_maneuver.hpp"
#include "pf_tracker/core/sim/link_impairments.hpp"
#include "pf_tracker/core/sim/trajectory.hpp"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pf_tracker {

/// A static or moving vertical cylinder (infinite height): clearance is measured horizontally.
struct CylinderObstacle {
  std::string id = "cylinder";
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();    ///< axis point; z ignored [m]
  double radius_m = 0.25;                                ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
};

/// What the drone's hull of radius hull_radius_m sees of the cylinder (clearance may be negative
/// when they intersect). Throws std::invalid_argument if the drone is on the axis.
ObstacleSample sampleCylinder(const CylinderObstacle& obstacle, const Eigen::Vector3d& drone_position_W,
                              double hull_radius_m);

struct ClosedLoopConfig {
  FieldConfig field;
  MappingConfig mapping;
  DynamicsParams dynamics;
  double command_latency_s = 0.1;   ///< cmd_vel takes this long to act on the drone [s]
  /// The controller sees the drone's state this old (mocap + filter delay) [s].
  double measurement_latency_s = 0.0;
  double control_rate_hz = 40.0;    ///< the controller's update rate [Hz]
  double physics_dt_s = 0.002;      ///< integration step [s]
  double duration_s = 12.0;         ///< simulated time [s]
  double hull_radius_m = 0.3;       ///< AR.Drone 2.0 with indoor hull, centre to hull edge [m]
  double settle_band_m = 0.05;      ///< settling band around the standoff distance [m]
  DynamicsState initial;            ///< drone start (hovering at the tracking altitude)
  /// Target at t = 0; it moves with its constant velocity_W (zero: static, as in experiments 1-2).
  TargetState target;
  /// When set, the target follows this trajectory instead (position and velocity at time t; e.g. the
  /// scenario's walking person). Trajectories are stateful: give every run its own.
  std::shared_ptr<Trajectory> target_trajectory;
  std::vector<CylinderObstacle> obstacles;
  /// Jitter on command_latency_s (commands keep their order) and AT loss (a lost command leaves the
  /// previous one in effect, as on the drone); the navdata fields are not used here.
  LinkImpairmentConfig link;
  /// Wind gusts as the emulator's: an Ornstein-Uhlenbeck acceleration per horizontal axis with this
  /// standard deviation [m/s^2] (0 = calm) and correlation time [s], seeded.
  double wind_gust_mps2 = 0.0;
  double wind_gust_time_constant_s = 2.0;
  unsigned wind_seed = 1;
  /// Tracking metrics (tracking_rms_m, tracking_max_m, yaw_rms_rad) start here; negative: at half the run [s].
  double tracking_from_s = -1.0;
  /// The drone holds its start position (HOVER: the field's hold, the mapping running) this long
  /// before TRACK, as the full stack does after takeoff (scripts/metrics_node.py: 1 s in hover).
  /// Every time and metric counts from TRACK (t = 0); the target stays at its t = 0 pose meanwhile [s].
  double hover_before_track_s = 0.0;
  /// Fly the identification manoeuvre (IdentificationManeuver, around the start) at the beginning of
  /// the hover before TRACK, as ControllerCore does after takeoff with identify_after_takeoff; the rest
  /// of hover_before_track_s the drone holds the start again.
  bool identification_maneuver = false;
  IdentificationManeuverConfig maneuver;
  /// When the manoeuvre ends confident, raise the tilt limit (plant and mapping) as ControllerCore's
  /// auto_tilt_limit does: tiltLimitForNominalAuthority of the identified model, when it gives more
  /// than tilt_limit_min_gain more full-tilt acceleration (tiltLimitRaiseWorthwhile). The drone holds the firmware hover for
  /// tilt_limit_switch_s meanwhile (the driver's push and read-back on the full stack).
  bool auto_tilt_limit = false;
  double tilt_limit_min_gain = 0.07;
  double tilt_limit_switch_s = 0.5;
  /// The controller sees the mocap filter's estimate (BodyFilter on noisy positions sampled at
  /// mocap_rate_hz), as in the full stack, instead of the true state (both after
  /// measurement_latency_s): the velocity is then the filter's, with its noise and lag.
  bool mocap_filter = false;
  double mocap_rate_hz = 120.0;   ///< [Hz]
  double mocap_noise_m = 1e-3;    ///< position noise std per axis (mocap_sim's default) [m]
  unsigned mocap_seed = 1;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// One logged control tick.
struct ClosedLoopSample {
  double t_s = 0.0;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double target_distance_m = 0.0;   ///< horizontal drone centre to target [m]
  double min_clearance_m = 0.0;     ///< smallest hull clearance to any obstacle; +inf if none [m]
  CommandFractions command;
};

struct ClosedLoopResult {
  std::vector<ClosedLoopSample> samples;
  /// Time after which | horizontal distance to target - standoff | stays <= settle_band for the rest
  /// of the run; negative if it never settles [s].
  double settling_time_s = -1.0;
  /// How far the drone went past the standoff circle toward the target: max(0, r_s - closest) [m].
  double overshoot_m = 0.0;
  double closest_approach_m = 0.0;  ///< smallest horizontal drone-centre-to-target distance [m]
  /// Smallest hull-to-surface clearance to any obstacle over the run; +inf if none [m].
  double min_clearance_m = 0.0;
  /// Smallest drone-centre-to-obstacle-surface distance (= min clearance + hull radius) [m].
  double min_center_distance_m = 0.0;
  bool entered_safety_margin = false;  ///< clearance ever < field.safety_margin_m
  bool reached = false;                ///< settled by the end of the run
  double final_error_m = 0.0;          ///< | distance to target - standoff | at the end [m]
  /// RMS and max of | distance to target - standoff | over the second half of the run [m]
  /// (the steady tracking error for a moving target).
  double tracking_rms_m = 0.0;
  double tracking_max_m = 0.0;
  /// RMS of the heading error toward the target over the same window [rad].
  double yaw_rms_rad = 0.0;
  /// Length of the target's path over the run (proof that a moving target moved) [m].
  double target_path_m = 0.0;
  /// Drift along the standoff ring over the tracking window: arc length between the drone's bearing
  /// from the target at tracking_from_s and at the end, r_s |wrap(b_end - b_start)| [m].
  double ring_drift_m = 0.0;
  /// The identifier at the end of the run (valid=false when identify is off).
  PlantEstimate final_estimate;
  /// First time the mapping used identified constants; negative if never [s].
  double identified_from_s = -1.0;
  /// Time after which the estimate used (identified, else the constants) stays within 10 % of the
  /// plant's drag and thrust gain for the rest of the run; negative if never [s].
  double within_10pct_from_s = -1.0;
  /// When the identification manoeuvre ended, counted from TRACK (so negative); +1 when it was not
  /// flown or had not ended by TRACK [s].
  double maneuver_done_s = 1.0;
  bool maneuver_identified = false;  ///< the manoeuvre ended with a confident estimate
  double tilt_limit_rad = 0.0;       ///< the tilt limit at the end (auto_tilt_limit may have raised it) [rad]
  /// The model the mapping used at the end.
  MappingModel final_model;
};

/// Runs the loop. Throws std::invalid_argument (config) or propagates a core exception.
ClosedLoopResult runClosedLoop(const ClosedLoopConfig& config);

/// The paper's experiment 1: static target at the origin, drone 4.2 m away on -x, altitude 1 m.
ClosedLoopConfig experiment1(MappingKind mapping);
/// Experiment 2: drone 5.2 m away, a 0.2 m-radius cylinder exactly on the line, its axis 2.6 m from the target.
ClosedLoopConfig experiment2(MappingKind mapping);
/// Experiments 3 and 4 need a trajectory: the scene of a scenario YAML (config/scenarios/exp*.yaml),
/// taking the drone `drone` (its x, y, yaw; altitude = tracking altitude), its target body's trajectory
/// and, if the experiment lists one for this drone, its obstacle (a cylinder body). duration_s and
/// skip_s come from the file's `experiment`. Throws std::invalid_argument naming what is missing.
ClosedLoopConfig experimentFromScenario(const std::string& scenario_file, const std::string& drone, MappingKind mapping);

}  // namespace pf_tracker
