// Mission mode machine of one drone: LANDED, TAKING_OFF, HOVER, TRACK, LANDING, EMERGENCY.
//
// Pure logic, no ROS and no clock of its own: every call receives the current inputs (state
// freshness, battery, the flight state the drone reports) and returns what to do. Mode requests
// that make no sense (TRACK while landed, TRACK without a fresh target, TAKEOFF on a low battery)
// are refused with a human-readable reason; safety rules (low battery lands, navdata emergency)
// are applied on every update().
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>

namespace pf_tracker {

/// Mission modes; values equal pf_tracker/ControllerState's constants.
enum class MissionMode : std::uint8_t {
  Landed = 0,
  TakingOff = 1,
  Hover = 2,
  Track = 3,
  Landing = 4,
  Emergency = 5,
};

/// What an operator (GUI, service, script) may ask for; the strings of srv/SetMode.srv.
enum class ModeRequest { Takeoff, Hover, Track, Land, Emergency, Reset };

/// The drone's own flight state as reported in navdata (ardrone_autonomy's `state` field).
enum class FlightState { Unknown, Landed, TakingOff, Flying, Hovering, Landing, Emergency };

/// A command the controller must send to the driver as a consequence of a transition.
enum class DriverAction { None, Takeoff, Land, Reset };

/// "LANDED", "TAKING_OFF", "HOVER", "TRACK", "LANDING", "EMERGENCY".
const char* toString(MissionMode mode);
/// "TAKEOFF", "HOVER", "TRACK", "LAND", "EMERGENCY", "RESET".
const char* toString(ModeRequest request);
const char* toString(DriverAction action);

/// Parses a SetMode request string (case-insensitive, surrounding blanks ignored);
/// std::nullopt when it is not one of the six.
std::optional<ModeRequest> parseModeRequest(const std::string& text);

/// Maps ardrone_autonomy's navdata state number (0 unknown, 1 inited, 2 landed, 3 flying,
/// 4 hovering, 5 test, 6 taking off, 7 goto fix point/flying, 8 landing, 9 looping) to FlightState.
/// Emergency is not a state number in ardrone_autonomy; pass emergency=true when the drone's
/// emergency bit is set (state 0 with the emergency flag).
FlightState flightStateFromNavdata(int state, bool emergency);

/// True when the drone is (or may be) in the air in this mode.
bool isAirborne(MissionMode mode);

/// Result of checking one stamped state (own odometry or target odometry) at time now_s.
struct StateCheck {
  bool ok = false;
  std::string reason;  ///< "" when ok, else e.g. "own odom stale (0.42 s > 0.20 s)"
};

/// Checks that a state was received, is finite and is not older than stale_after_s.
/// `what` names the state in the reason ("own odom", "target odom").
/// received=false gives "<what> never received". Throws std::invalid_argument when
/// stale_after_s is not positive.
StateCheck checkState(const std::string& what, bool received, double stamp_s, double now_s,
                      const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                      double stale_after_s);

/// Inputs of the mode machine at one instant.
struct MissionInputs {
  double now_s = 0.0;             ///< current time [s] (any monotonic epoch)
  StateCheck own;                 ///< own odometry freshness/validity
  StateCheck target;              ///< target odometry freshness/validity
  double battery_percent = -1.0;  ///< from navdata [%]; negative = unknown
  FlightState flight = FlightState::Unknown;
  bool navdata_ok = false;        ///< navdata arriving (link alive)
};

struct MissionConfig {
  double battery_land_percent = 20.0;  ///< at or below this (while airborne) the drone lands [%]
  double battery_takeoff_percent = 25.0;  ///< TAKEOFF refused below this [%]
  double takeoff_timeout_s = 10.0;     ///< no flying state reported by then -> land [s]
  double landing_timeout_s = 15.0;     ///< no landed state reported by then -> LANDED anyway [s]
  bool require_navdata = true;         ///< TAKEOFF refused without navdata
  /// After RESET the drone's emergency flag takes a moment to clear: navdata emergency is ignored for
  /// up to this long (until the flag has cleared once), then it counts again [s].
  double reset_clear_timeout_s = 3.0;
  /// Failsafe ladder, first rung: while the own state is stale or invalid the drone is in its own
  /// (firmware) hover; if it has not come back after this long, the drone lands [s], > 0.
  double own_lost_land_after_s = 3.0;

  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Outcome of a request or an update.
struct Transition {
  bool accepted = true;     ///< false: request refused (mode unchanged), see reason
  bool changed = false;     ///< the mode changed
  MissionMode from = MissionMode::Landed;
  MissionMode to = MissionMode::Landed;
  DriverAction action = DriverAction::None;  ///< to send to the driver now
  std::string reason;       ///< refusal reason, or why an automatic transition happened
};

class MissionMachine {
 public:
  /// Throws std::invalid_argument when config is invalid.
  explicit MissionMachine(const MissionConfig& config = MissionConfig());

  MissionMode mode() const { return mode_; }
  /// Time of the last mode change [s] (inputs' clock).
  double modeSince() const { return mode_since_s_; }
  /// Reason of the last refused request ("" if none so far).
  const std::string& lastRefusal() const { return last_refusal_; }
  const MissionConfig& config() const { return config_; }

  /// Operator request. A refused request leaves the mode unchanged and sets lastRefusal().
  Transition request(ModeRequest request, const MissionInputs& in);

  /// Automatic transitions, called on every input update (and by a slow watchdog timer):
  /// TAKING_OFF -> HOVER once the drone reports flying/hovering (LANDING on timeout);
  /// LANDING -> LANDED once it reports landed (or on timeout); airborne and battery at or below
  /// battery_land_percent -> LANDING; navdata emergency -> EMERGENCY; drone reports landed while
  /// HOVER/TRACK -> LANDED; own state stale or invalid for own_lost_land_after_s in HOVER/TRACK ->
  /// LANDING (the hover in between is holdReason's); LANDED and the first known flight state says
  /// airborne (this controller was restarted under a flying drone: a crashed manager, a respawned
  /// nodelet) -> LANDING: a restart never resumes a mission it does not remember.
  Transition update(const MissionInputs& in);

  /// Why the drone must be in its own hover (all-zero cmd_vel) right now, "" when a computed
  /// command may be sent. Non-empty in every mode but HOVER and TRACK, and in those when the own
  /// state (or, in TRACK, the target state) is stale or invalid or navdata is missing.
  std::string holdReason(const MissionInputs& in) const;

 private:
  Transition go(MissionMode to, DriverAction action, const std::string& reason, double now_s);
  Transition refuse(ModeRequest request, const std::string& why);

  MissionConfig config_;
  MissionMode mode_ = MissionMode::Landed;
  double mode_since_s_ = 0.0;
  std::string last_refusal_;
  bool reset_pending_ = false;   // RESET sent, the drone's emergency flag not seen clear yet
  double own_bad_since_s_ = -1.0;  // since when the own state is stale/invalid while airborne; < 0: fine
  double reset_sent_s_ = 0.0;
  bool flight_seen_ = false;  // a known flight state has reached update() since construction
};

}  // namespace pf_tracker
