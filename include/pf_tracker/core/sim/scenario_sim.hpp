// Core-only multi-drone scenarios for the safety layer (no ROS, no network): N drones, each with its
// own ControllerCore (model mapping), the emulator's dynamics (DroneDynamics), a command latency and
// a measurement age, among static boxes and cylinders, moving bodies (people) and each other. Every
// drone sees what the obstacle map would report: the map (Static), people and bodies (Body, with
// their velocity; the targets of the OTHER drones included) and the other drones (Drone, centre).
// Judged on ground truth at every physics step: hull clearance to every obstacle and body, drone
// separation in the downwash ellipsoid's metric, reached or not, time. scripts/run_scenarios.py
// runs the suite (`make scenarios`) through the pf_scenarios tool.
#pragma once

#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/fleet/formation.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"
#include "pf_tracker/core/sim/trajectory.hpp"

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace pf_tracker {

/// A vertical box (infinite height): horizontal rectangle [min, max] [m].
struct ScenarioBox {
  std::string id;
  Eigen::Vector2d min_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_W = Eigen::Vector2d::Zero();
};

/// A vertical cylinder (infinite height), static or moving with a constant velocity from start_s on
/// (a person walking through: role Body) [m, m/s, s].
struct ScenarioCylinder {
  std::string id;
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  ///< at t = 0
  double radius_m = 0.25;
  Eigen::Vector2d velocity_W = Eigen::Vector2d::Zero();
  double start_s = 0.0;  ///< it stands still before this time
  double stop_s = std::numeric_limits<double>::infinity();  ///< and after this one
  bool body = false;     ///< a person/moving body (non-cooperative), not part of the map
};

/// What a drone tracks: a person (then an obstacle for every OTHER drone) or a marker (a goal only).
struct ScenarioTarget {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();
  bool person = false;
  double radius_m = 0.25;  ///< a person's cylinder (as an obstacle for the others) [m]
};

struct ScenarioDrone {
  std::string name;
  Eigen::Vector3d start_W = Eigen::Vector3d(0, 0, 1);
  double yaw_rad = 0.0;
  ScenarioTarget target;
};

/// A drone leaves (join = false) or joins a formation at t_s while the others fly; the leaver holds
/// where it is (HOVER) and stays an obstacle, a joiner is switched to TRACK and gets a slot.
struct ScenarioFormationEvent {
  double t_s = 0.0;
  std::string drone;
  bool join = false;
};

/// Several drones around one target in the slots of a Formation (core/fleet), as the fleet's
/// FormationNodelet runs it. The target is a person (an obstacle for every drone outside this
/// formation). Members are config.drones (names of Scenario.drones); their ScenarioDrone.target is
/// ignored.
struct ScenarioFormation {
  FormationConfig config;
  ScenarioTarget target;                  ///< constant-velocity target unless trajectory is set
  std::shared_ptr<Trajectory> trajectory; ///< the target's path (e.g. a walking person); stateful: one per run
  std::vector<ScenarioFormationEvent> events;
};

struct Scenario {
  std::string name;
  std::string description;
  /// Physically feasible for the guarantee (the drone can keep the margin): asserted; the others are
  /// reported with their clearance (e.g. a body faster than the drone can flee).
  bool feasible = true;
  /// Reaching is expected (false e.g. for a gap too narrow with no way around) [-].
  bool expect_reached = true;
  double duration_s = 20.0;
  double reach_band_m = 0.2;   ///< a drone has reached when within this of its standoff goal [m]
  std::vector<ScenarioDrone> drones;
  std::vector<ScenarioBox> boxes;
  std::vector<ScenarioCylinder> cylinders;
  ControllerConfig controller;  ///< for every drone (geofence included)
  double command_latency_s = 0.1;
  double measurement_age_s = 0.02;
  double control_rate_hz = 50.0;
  double sensing_range_m = 3.5;  ///< obstacles reported up to this hull clearance (the map's influence)
  double hull_radius_m = 0.3;
  /// The airframe every drone flies (nominal: the model the `model` mapping starts from); its tilt
  /// limit is the controller's (controller.mapping.limits), as the firmware's is the driver's.
  DynamicsParams plant;
  /// Each drone follows the navigation function's carrot over the static obstacles (false: the
  /// paper's field alone, for comparison), replanned every replan_period_s and when the goal moves.
  bool navigation = true;
  double replan_period_s = 0.3;
  std::vector<ScenarioFormation> formations;
  /// Slot errors are judged from this time on, and again this long after every join/leave [s].
  double formation_settle_s = 8.0;
};

struct ScenarioResult {
  std::string name;
  bool feasible = true;
  bool expect_reached = true;
  double min_static_clearance_m = 0.0;  ///< hull to map obstacle surface, over every sample; +inf if none [m]
  double min_body_clearance_m = 0.0;    ///< hull to people/bodies (incl. other drones' targets); +inf if none
  double min_peer_ellipsoid_m = 0.0;    ///< |S dp| - peer_horizontal_m between drones; +inf if one drone
  double min_peer_center_m = 0.0;       ///< smallest centre-to-centre distance between drones [m]
  bool contact = false;                 ///< any clearance < 0 (or ellipsoid metric < 0)
  bool margin_kept = false;             ///< every clearance >= its margin (ellipsoid: >= peer margin)
  bool reached = false;                 ///< every drone within reach_band of its goal at the end
  double reach_time_s = -1.0;           ///< first time every drone was within the band for good [s]
  int infeasible_steps = 0;             ///< control steps with safety status infeasible (all drones)
  int own_hover_steps = 0;              ///< control steps with an all-zero command while flying
  std::string first_infeasible;         ///< the first infeasible step: time, drone, rows near it
  std::vector<std::vector<Eigen::Vector3d>> paths;  ///< per drone, every control step [m]
  std::vector<std::vector<Eigen::Vector2d>> body_paths;  ///< per moving cylinder / person target [m]
  /// Per control step: the smallest drone centre distance at that instant (ground truth) [m].
  std::vector<double> min_peer_center_per_step_m;
  /// Formations: every member's distance to its slot, RMS and max over the judged window [m].
  double slot_error_rms_m = 0.0;
  double slot_error_max_m = 0.0;
  /// Formations: the largest |bearing spacing - 360/N| between ring neighbours over the judged window [deg].
  double spacing_error_max_deg = 0.0;
  int slot_assignments = 0;               ///< assignments made (start + one per join/leave)
  double controller_cpu_s = 0.0;          ///< CPU time in ControllerCore::step over the run [s]
  long controller_steps = 0;              ///< ControllerCore::step calls with a computed command
  std::vector<std::vector<Eigen::Vector3d>> target_paths;  ///< per formation, every control step [m]
  /// Per formation, every control step: the members' names and slot positions (for plots).
  std::vector<std::vector<std::vector<std::pair<std::string, Eigen::Vector3d>>>> slot_paths;
};

/// Runs one scenario. Throws std::invalid_argument for a bad scenario or config.
ScenarioResult runScenario(const Scenario& scenario);

/// The suite (`make scenarios`): U-shape, broad wall, gaps, bodies crossing at 0.5-3 m/s from the
/// front/side/behind, two drones head-on, four and eight drones swapping, a person through a fleet.
std::vector<Scenario> scenarioSuite();

/// Three drones in a formation at 120 deg around a walking person (<= 0.8 m/s; the demo's and the
/// rostest's scene in the core): even spacing, the ring fixed in the world (set
/// formations[0].config.frame for the turning ring); `with_leave_join` adds drone3 leaving (it lands)
/// at 25 s and joining again (takes off) at 40 s (then duration 60 s, else 30 s).
Scenario formationPersonScenario(bool with_leave_join);

/// The scale scene: n drones (a multiple of 5) in a large room of 9 m cells, one target walking a 1 m
/// circle at 0.4 m/s in each cell with a formation of five (world frame) around it. The drones start in
/// columns of five between neighbouring cells and each column flies to the OTHER cell's formation, so
/// the two columns of a pair swap through each other, then follow. Deterministic for a given seed.
Scenario fleetScaleScenario(int n, unsigned seed = 1);

}  // namespace pf_tracker
