// From the field's desired world velocity to AR.Drone command fractions (ardrone_autonomy cmd_vel
// semantics, DESIGN.md section 3): two mappings measured side by side, `paper` and `model`.
// Pure C++ + Eigen, no ROS.
#pragma once

#include <Eigen/Core>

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
  double velocity_loop_gain_per_s = 10.0;
  /// Horizon the model predicts the drone's velocity over before closing the loop, to cover the
  /// command latency (100 ms default of the emulator; set it to the real link's latency) [s]. 0: off.
  double prediction_horizon_s = 0.1;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Input of one mapping step.
struct MappingInput {
  Eigen::Vector3d velocity_command_W = Eigen::Vector3d::Zero();  ///< field's v_command [m/s]
  double yaw_rate_command_radps = 0.0;                            ///< CCW positive [rad/s]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();           ///< drone's measured velocity [m/s]
  double yaw_rad = 0.0;                                           ///< drone's heading [rad]
  double stamp_s = 0.0;  ///< time of this step (monotonic) [s]; used by the model's predictor
};

/// Result of one mapping step, with the intermediate values for display.
struct MappingOutput {
  CommandFractions command;                                   ///< what to publish on cmd_vel
  Eigen::Vector3d velocity_command_B = Eigen::Vector3d::Zero();  ///< field velocity in the body frame
  Eigen::Vector3d predicted_velocity_W = Eigen::Vector3d::Zero();  ///< model: v at stamp + horizon
  bool clamped = false;  ///< a tilt (or climb/yaw) fraction hit +-1; the tilt kept its direction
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
  void reset();
  const MappingConfig& config() const { return config_; }

 private:
  struct Sent {
    double stamp_s;
    Eigen::Vector2d tilt_W;  // horizontal unit-thrust component commanded, world frame
  };
  MappingConfig config_;
  std::vector<Sent> history_;  // oldest first, within the prediction horizon
  Eigen::Vector2d tilt_state_W_ = Eigen::Vector2d::Zero();  // modelled (lagged) tilt at last stamp
  double last_stamp_s_ = 0.0;
  bool has_last_ = false;
};

}  // namespace pf_tracker
