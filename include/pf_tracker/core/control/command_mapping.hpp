// From the field's desired world velocity to AR.Drone command fractions (ardrone_autonomy cmd_vel
// semantics, DESIGN.md section 3): two mappings measured side by side, `paper` and `model`.
// Pure C++ + Eigen, no ROS.
#pragma once

#include "pf_tracker/core/ident/plant_identifier.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace pf_tracker {

/// Firmware limits the command fractions are relative to (indoor defaults of ardrone_autonomy's
/// ardrone.launch). The driver sends the same values to the drone as CONFIG.
struct DroneLimits {
  double euler_angle_max_rad = 0.21;   ///< control:euler_angle_max, tilt at |fraction| 1 [rad], (0, 0.52]
  double control_vz_max_mps = 0.7;     ///< control:control_vz_max, climb rate at fraction 1 [m/s]
  double control_yaw_radps = 1.75;     ///< control:control_yaw, yaw rate at fraction 1 [rad/s]
  /// Throws std::invalid_argument naming the field ("DroneLimits.euler_angle_max_rad ...").
  void validate() const;
};

/// One cmd_vel, as fractions in [-1, 1] (ardrone_autonomy semantics):
///  linear_x  > 0: fly forward  (PCMD pitch = -linear_x, nose down),
///  linear_y  > 0: fly left     (PCMD roll  = -linear_y),
///  linear_z  > 0: climb, fraction of control_vz_max,
///  angular_z > 0: turn left (CCW seen from above), fraction of control_yaw (PCMD yaw = -angular_z).
/// All four exactly zero (and angular x/y zero, which we never set) means the drone's own hover.
struct CommandFractions {
  double linear_x = 0.0;
  double linear_y = 0.0;
  double linear_z = 0.0;
  double angular_z = 0.0;
  /// True when every component is exactly 0 (ardrone_autonomy then sends the hover flag).
  bool isHover() const { return linear_x == 0.0 && linear_y == 0.0 && linear_z == 0.0 && angular_z == 0.0; }
};

enum class MappingKind {
  Paper,  ///< body-frame field velocity times a constant straight into tilt fractions (the paper's Matlab)
  Model,  ///< inner velocity loop on the identified dynamics with drag feed-forward
};

/// "paper" / "model" (exact, lower case). Throws std::invalid_argument("mapping must be 'paper' or
/// 'model', got '<text>'") otherwise.
MappingKind parseMappingKind(const std::string& text);
const char* toString(MappingKind kind);

struct MappingConfig {
  MappingKind kind = MappingKind::Model;
  DroneLimits limits;

  // ---- paper ----
  /// Tilt fraction per m/s of body-frame desired velocity [s/m]. The paper sent its velocity scaled
  /// into tilt; 0.27 ~ 1 / (c2 * euler_angle_max) makes full tilt correspond to the drone's terminal
  /// speed (3.7 m/s at 12 deg), so a constant velocity is held without steady error.
  double paper_tilt_per_mps = 0.27;
  /// Climb fraction per m/s of desired vertical velocity [s/m] (1/control_vz_max is exact).
  double paper_climb_per_mps = 1.0 / 0.7;

  // ---- model (DESIGN.md section 5 identified dynamics; defaults are tum_ardrone's) ----
  double drag_per_s = 0.58;              ///< c1 of dv/dt = c1 (c2 f - v) [1/s]
  double thrust_speed_mps = 17.8;        ///< c2 [m/s]
  double tilt_time_constant_s = 0.1;     ///< first-order lag of roll/pitch [s]
  double vertical_rate_per_s = 1.4;      ///< dvz/dt = k (u_z vz_max - vz) [1/s]
  /// Bandwidth of the inner horizontal velocity loop: commanded acceleration K (v_des - v_pred) [1/s].
  /// 8 (10 until session 11): on the full stack (120 Hz through the mocap filter, the driver and the
  /// emulator) a drone hovering in a person's repulsion wobbled at 10 (cmd_vel +-0.2-0.9 of full tilt,
  /// still at 0.06-0.18 m/s after the rostest's 8 s wait for rest, 2 runs of safety_head_on); at 8 at
  /// rest in 3.1-3.4 s (0.01-0.05 m/s). make sweep's goal domain at 8: every goal met in every run, as at 10.
  double velocity_loop_gain_per_s = 8.0;
  /// Cap on that gain from the tilt lag tau of the model in use (identified or configured): the gain
  /// is min(velocity_loop_gain_per_s, velocity_loop_lag_product / tau) [-]. The loop K / (s (tau s + 1))
  /// under the position loop and the link's jitter loses its phase margin as K tau grows: at tau 0.2 s
  /// and K 10 experiment 1 limit-cycled (+-4 cm, full tilt, 1 Hz) in 61 of 648 core runs with 0.05-0.2 s
  /// latency, 5 with K 8 (1.6 / 0.2 s); at tau 0.1 s the cap (16) does not bite. With the default gain
  /// of 8 it does not bite at all (the floor below is 8): it guards a gain configured above 8. 0: no cap.
  double velocity_loop_lag_product = 1.6;
  /// The cap never takes the gain below this [1/s]: with a slower inner loop the position loop outruns
  /// it (tau 0.3 s, K 5.3: experiment 1 overshot 0.28-0.30 m against 0.12-0.14 m with K 10, 0.15-0.19 m
  /// with K 8).
  double velocity_loop_gain_min_per_s = 8.0;
  /// How much of a raised tilt limit's extra authority the approach profile counts: the exponent of
  /// sin(limit) / sin(0.21 rad) in approachAuthorityRatio() [0, 1]. A weak airframe at a raised limit
  /// has its nominal full-tilt acceleration back, but less drag to brake with and, at 0.2 s tilt lag,
  /// overshoots a profile planned on all of it. `make sweep` (experiment 1, goal domain, 216 runs,
  /// lambda1 2.5, session 8): 0 -> 197 met, 0.25 -> 209, 0.5 -> 209, 1 -> 193 (overshoot 0.05-0.15 m
  /// at drag -30 %). With the 4 s identification flight and the trim fixes (session 10, three seed
  /// sets of 216): 0.15 -> 213 on the sweep's seeds, 0.25 -> 215 / 213 / 212, 0.5 -> 216 / 214 / 213,
  /// 0.65 -> 215 / 212 / 213 (overshoots at drag -30 %, gain +30 %); the misses at 0.25 were drag and
  /// gain -30 % settling in 3.21-3.30 s, braking on less than the raised limit gives.
  double approach_tilt_credit = 0.5;
  /// The approach profile also leaves out the share of the braking tilt that the trim's cancellation
  /// takes (approachAuthorityRatio(toward_W, yaw)): a trim estimate b pushing toward the goal leaves
  /// c1 c2 sin(limit) - b.toward of the full-tilt deceleration (a 2 deg trim on the pitch axis takes
  /// 17 % of it at 0.21 rad). `make sweep`, experiment 1's goal-domain runs, three seed sets of 216
  /// (session 10): off 216 / 214 / 213, on 216 / 216 / 214; the misses it removes were at 2 deg trim,
  /// overshooting by up to 0.10 m with the braking saturated for ~1 s.
  bool approach_counts_trim = true;
  /// Horizon the model predicts the drone's velocity over before closing the loop, to cover the
  /// command latency (100 ms default of the emulator; set it to the real link's latency) [s]. 0: off.
  double prediction_horizon_s = 0.1;

  // ---- adaptation (issue 12, doc/readme/controller.md "Adaptation") ----
  /// Identify c1, c2 and the command latency online (PlantIdentifier, from the tilt sent and the mocap
  /// velocity that followed) and let the `model` mapping use them once identify_min_confidence is
  /// reached (inside the identifier's bounds). false: today's fixed constants above.
  bool identify = true;
  /// Confidence (PlantEstimate::confidence) from which the estimates replace the constants [0, 1]
  /// (0.5: relative standard deviation of c1 and c2 at most 10 %).
  double identify_min_confidence = 0.5;
  /// Once in use, the estimate stays in use while it is valid and its confidence >= this (hysteresis,
  /// <= identify_min_confidence): the confidence hovers around 0.5 after a short flight, and a drone
  /// that fell back to the nominal constants at TRACK and switched to the identified ones mid-approach
  /// overshot experiment 1 by 0.13 m (full stack, drag -30 %, measured).
  double identify_release_confidence = 0.25;
  /// The estimator's tuning; its nominal c1, c2 and tilt lag are overwritten with the constants above.
  /// Its bank spans the delays and tilt lags 0.1 / 0.2 / 0.3 s (the chosen lag is used by the predictor);
  /// The velocity it learns from is the mocap filter's (BodyFilter, a constant-acceleration Kalman
  /// filter that amplifies a tilt change's response by up to 1.4x around 2 Hz): the identifier passes
  /// its command regressor through the same filter (velocity_filter_jerk_psd = the mocap nodelet's
  /// jerk_psd); taken as the truth it read as drag (c1 +20-30 % in the core loop with the filter, as in
  /// the full stack). 0.4 s windows, 10 before any confidence: the identification flight then ends
  /// confident in all but 1 of experiment 1's 162 goal-domain runs (14 with 0.2 s windows).
  PlantIdentifierConfig identifier = [] {
    PlantIdentifierConfig c;
    c.tilt_candidates_s = {0.1, 0.2, 0.3};
    c.window_s = 0.4;
    c.min_updates = 10;
    c.velocity_filter_jerk_psd = 2.0;  // the mocap nodelet's BodyFilter (its default jerk_psd)
    // 12.5 ms apart: c1 moves ~1 % per ms of delay error, and a jittered link's effective delay falls
    // between 25 ms candidates (at 120 Hz, +-25 ms jitter: c1 -8 % with 25 ms steps, measured).
    c.delays_s.clear();
    for (int i = 0; i <= 20; ++i) c.delays_s.push_back(0.05 + 0.0125 * i);
    return c;
  }();
  /// `model`: estimate the steady acceleration bias (flat trim, steady wind) and cancel it.
  bool trim_compensation = true;
  /// `paper`: the same bias estimate cancelled as a tilt offset; the paper's law otherwise (default
  /// off: `paper` stays the paper's controller unless asked).
  bool paper_trim = false;
  /// Time constant of the bias estimate (disturbance observer on the one-step velocity prediction) [s].
  double trim_time_constant_s = 1.5;
  /// Anti-windup: |bias| is kept at or below c1 c2 sin(trim_max_rad) of the model in use [rad], in
  /// [0, 0.2] (0.06: 3.4 deg, 0.62 m/s^2 on the nominal airframe). A trim is an angle, and its
  /// acceleration grows with c1 c2: the bound fixed at 0.6 m/s^2 (`trim_max_mps2` until session 9) held
  /// a 2 deg trim on both axes to 70 % of itself on a drag and gain +30 % airframe (measured).
  double trim_max_rad = 0.06;
  /// `model`: rotate the world command into the body frame with the heading predicted for the moment
  /// the drone applies it (measurement age + latency ahead, from the yaw rates sent, plus the tilt lag
  /// under the yaw rate sent now), not the measured one. (It was off by default while it cost 3 mm of
  /// the 0.5 m wall margin in test_controller_safety's full-speed wall approach: a drone flown exactly
  /// on the barrier loses whatever its velocity loop lags by; SafetyConfig::tracking_buffer_m now
  /// absorbs that.)
  bool heading_prediction = true;
  /// `model`: the controller evaluates the field at the state the drone will be in when the command
  /// takes effect (CommandMapper::predict: position and velocity from the measurement's stamp to now +
  /// latency, on the same model as the velocity prediction), not at the measured one. Without it the
  /// velocity loop is predicted but the position is not: at 2 m/s and 0.25 s of latency and tilt lag
  /// the field asks for braking half a metre late (issue 12, doc/readme/controller.md).
  bool predict_position = true;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The identifier configuration a mapping runs: config.identifier with the nominal c1, c2 and tilt lag
/// of the mapping's constants.
PlantIdentifierConfig identifierConfigFor(const MappingConfig& config);

/// Input of one mapping step.
struct MappingInput {
  Eigen::Vector3d velocity_command_W = Eigen::Vector3d::Zero();  ///< field's v_command [m/s]
  double yaw_rate_command_radps = 0.0;                            ///< CCW positive [rad/s]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();           ///< drone's measured velocity [m/s]
  double yaw_rad = 0.0;                                           ///< drone's heading [rad]
  double stamp_s = 0.0;  ///< time of this step (monotonic) [s]; used by the model's predictor
  /// How old velocity_W / yaw_rad are at stamp_s (stamp_s - the mocap sample's stamp) [s], >= 0: the
  /// predictor's horizon counts from the sample, not from stamp_s.
  double measurement_age_s = 0.0;
};

/// The horizontal model the mapping used in one step, and where it came from.
struct MappingModel {
  double drag_per_s = 0.58;        ///< c1 used [1/s]
  double thrust_speed_mps = 17.8;  ///< c2 used [m/s]
  double latency_s = 0.1;          ///< prediction horizon after the measurement's age [s]
  double tilt_time_constant_s = 0.1;  ///< tilt lag the predictor used [s]
  double velocity_loop_gain_per_s = 8.0;  ///< inner-loop gain used, after the tilt-lag cap [1/s]
  bool identified = false;         ///< the identifier's estimates are in use (else the fixed constants)
  Eigen::Vector2d bias_mps2_W = Eigen::Vector2d::Zero();  ///< bias estimate cancelled (zero when off) [m/s^2]
  double predicted_yaw_rad = 0.0;  ///< heading the command was rotated with [rad]
};

/// Result of one mapping step, with the intermediate values for display.
struct MappingOutput {
  CommandFractions command;                                   ///< what to publish on cmd_vel
  Eigen::Vector3d velocity_command_B = Eigen::Vector3d::Zero();  ///< field velocity in the body frame
  Eigen::Vector3d predicted_velocity_W = Eigen::Vector3d::Zero();  ///< model: v at stamp + horizon
  bool clamped = false;  ///< a tilt (or climb/yaw) fraction hit +-1; the tilt kept its direction
  MappingModel model;    ///< the model used (both mappings report it; `paper` uses it only for the trim)
  PlantEstimate estimate;  ///< the identifier's latest estimate (valid=false when identify is off)
};

/// Whether the identified model is in use after this estimate, given whether it was before: it
/// starts at min_confidence and stays down to release_confidence (hysteresis); never when not valid.
bool identifiedModelInUse(bool was_in_use, const PlantEstimate& estimate, double min_confidence,
                          double release_confidence);

/// The tilt limit (the firmware's control:euler_angle_max) that gives an airframe of authority_ratio
/// (its c1 c2 over the nominal airframe's: drag_per_s thrust_speed_mps) the full-tilt acceleration the
/// nominal airframe has at nominal_limit_rad: asin(sin(nominal) / ratio), never below the nominal
/// limit (a stronger airframe keeps it), at most firmware_max_rad (0.52 rad, the firmware's range).
/// On a weak airframe the acceleration a person walking demands can exceed what full tilt gives at
/// 0.21 rad (issue 12: experiment 3 misses only there); the operator sets this per drone in the fleet
/// file (`euler_angle_max`). Throws std::invalid_argument when an input is not finite and positive.
double tiltLimitForNominalAuthority(double nominal_limit_rad, double authority_ratio, double firmware_max_rad = 0.52);

/// Whether raising the tilt limit from current_rad to wanted_rad is worth a change in flight: when it
/// gives more than min_gain more full-tilt acceleration (sin(wanted) / sin(current) - 1). The identified
/// c1 c2 is a few % off at the flight's end, so a raise smaller than that is the estimate's noise: an
/// absolute step (0.015 rad, 7 % at 0.21 rad) was only 3 % at an operator's 0.44 rad, and a loaded
/// machine's estimate asked for 0.459 there. Throws std::invalid_argument for a limit not finite and
/// positive or a negative min_gain.
bool tiltLimitRaiseWorthwhile(double current_rad, double wanted_rad, double min_gain);

/// Where the `model` predictor expects the drone when a command sent now takes effect.
struct MappingPrediction {
  Eigen::Vector3d displacement_W = Eigen::Vector3d::Zero();  ///< from the measured position [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();      ///< predicted velocity [m/s]
  double horizon_s = 0.0;  ///< measurement age + latency the prediction spans (0: none) [s]
};

/// Maps field output to command fractions. The `model` mapping remembers the commands it sent during
/// the last prediction horizon (to predict the velocity the drone will have when the new command
/// arrives); call reset() when the command stream is interrupted (hover, mode change).
/// map() throws std::invalid_argument naming the field for non-finite input or a stamp that goes
/// backwards; it then produces no command and leaves its memory unchanged.
class CommandMapper {
 public:
  /// Throws std::invalid_argument (MappingConfig::validate) on a bad configuration.
  explicit CommandMapper(const MappingConfig& config);

  MappingOutput map(const MappingInput& input);
  /// The state map() will predict for this input (its velocity_command_W is ignored), without changing
  /// anything: zero displacement and the measured velocity for `paper` or with predict_position off.
  /// Throws std::invalid_argument as map() does.
  MappingPrediction predict(const MappingInput& input) const;
  /// The command stream was interrupted: forget the commands sent (the estimates stay).
  void reset();
  /// The firmware's tilt limit changed (control:euler_angle_max, confirmed by the drone): fractions
  /// scale to it from now on; the identified model and the trim estimate stay. Throws
  /// std::invalid_argument (DroneLimits::validate) and then changes nothing.
  void setTiltLimit(double euler_angle_max_rad);
  /// Mode change: also forget the bias estimate (it restarts from zero).
  void resetDisturbance();
  const MappingConfig& config() const { return config_; }
  /// The horizontal gain of the model in use relative to the configured one: c1 c2 / (drag_per_s
  /// thrust_speed_mps), 1 until identified. The tilt limit does not count: this is what
  /// tiltLimitForNominalAuthority raises the limit for.
  double authorityRatio() const;
  /// The authority the approach profile plans with (PotentialField::setAuthority): authorityRatio()
  /// times (sin(tilt limit) / sin(the nominal 0.21 rad))^approach_tilt_credit.
  double approachAuthorityRatio() const;
  /// The same times (1 - the share of the full-tilt deceleration the trim estimate takes) when the
  /// drone brakes on its way toward_W (world frame; any length, zero: no way known) at heading
  /// yaw_rad, clamped to [0.5, 1] (approach_counts_trim; 1 while the trim is not estimated).
  double approachAuthorityRatio(const Eigen::Vector2d& toward_W, double yaw_rad) const;
  /// The model the mapping flies now: the identified one once confident (identified = true), else
  /// the configured constants (the safety filter plans its braking with it).
  MappingModel modelInUse() const { return activeModel(); }
  /// The identifier's latest estimate (valid=false while it has none or when identify is off).
  PlantEstimate estimate() const;

 private:
  struct Sent {
    double stamp_s;
    Eigen::Vector2d tilt_W;  // horizontal unit-thrust component commanded, world frame
    double yaw_rate_radps;   // yaw rate commanded
  };
  MappingModel activeModel() const;
  // The model integrated from (v, f, yaw) over [from, to] with the commands sent (each acting after
  // the model's latency); with_dynamics false keeps v (the `paper` mapping only turns the heading).
  struct Rollout {
    Eigen::Vector2d velocity_W = Eigen::Vector2d::Zero();
    Eigen::Vector2d tilt_W = Eigen::Vector2d::Zero();
    Eigen::Vector2d displacement_W = Eigen::Vector2d::Zero();
    double yaw_rad = 0.0;
  };
  Rollout rollout(const MappingModel& m, bool with_dynamics, Eigen::Vector2d v, Eigen::Vector2d f, double yaw_rad,
                  const Eigen::Vector2d& bias_W, double from_s, double to_s) const;
  // The modelled tilt at measured_at, from the last measurement's; *predicted_velocity_W gets the
  // velocity the model expected there (the last measured one when nothing was integrated).
  Eigen::Vector2d tiltAt(const MappingModel& m, double measured_at, Eigen::Vector2d* predicted_velocity_W,
                         const Eigen::Vector2d& bias_W) const;
  MappingConfig config_;
  std::optional<PlantIdentifier> identifier_;  // empty when identify is off
  std::vector<Sent> history_;  // oldest first, within the prediction horizon + measurement age
  Eigen::Vector2d tilt_state_W_ = Eigen::Vector2d::Zero();  // modelled (lagged) tilt at last_measurement_s_
  double last_stamp_s_ = 0.0;
  double last_measurement_s_ = 0.0;  // stamp of the last measurement (stamp_s - measurement_age_s)
  bool has_last_ = false;
  Eigen::Vector2d last_velocity_W_ = Eigen::Vector2d::Zero();  // measured at the last step
  bool last_clamped_ = false;
  bool estimate_in_use_ = false;  // the identified model is in use (identify_release_confidence hysteresis)
  Eigen::Vector2d bias_B_ = Eigen::Vector2d::Zero();  // trim estimate, body frame [m/s^2]
  double last_identifier_velocity_s_ = -1e300;
};

}  // namespace pf_tracker
