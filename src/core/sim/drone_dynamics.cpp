#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>

namespace pf_tracker {
namespace {

constexpr double kMaxSubStep_s = 0.005;
constexpr double kMaxStep_s = 0.1;

double clampUnit(double u) { return std::max(-1.0, std::min(1.0, u)); }

double lag(double value, double target, double time_constant_s, double dt_s) {
  return value + (target - value) * (1.0 - std::exp(-dt_s / time_constant_s));
}

}  // namespace

void DynamicsParams::validate() const {
  requirePositive("DynamicsParams.tilt_time_constant_s", tilt_time_constant_s);
  requirePositive("DynamicsParams.drag_per_s", drag_per_s);
  requirePositive("DynamicsParams.thrust_speed_mps", thrust_speed_mps);
  requirePositive("DynamicsParams.vertical_rate_per_s", vertical_rate_per_s);
  requirePositive("DynamicsParams.yaw_time_constant_s", yaw_time_constant_s);
  requirePositive("DynamicsParams.hover_brake_per_s", hover_brake_per_s);
  requireFinite("DynamicsParams.ground_height_m", ground_height_m);
  requireInRange("DynamicsParams.trim_roll_rad", trim_roll_rad, -0.2, 0.2);
  requireInRange("DynamicsParams.trim_pitch_rad", trim_pitch_rad, -0.2, 0.2);
  requireInRange("DynamicsParams.hover_drift_mps", hover_drift_mps, 0.0, 1.0);
  requireFinite("DynamicsParams.hover_drift_heading_rad", hover_drift_heading_rad);
}

DroneDynamics::DroneDynamics(const DynamicsParams& params, const DroneLimits& limits)
    : params_(params), limits_(limits) {
  params_.validate();
  limits_.validate();
  state_.position_W.z() = params_.ground_height_m;
}

void DroneDynamics::reset(const DynamicsState& state) {
  requireFinite("state.position_W", state.position_W);
  requireFinite("state.velocity_W", state.velocity_W);
  requireFinite("state.roll_rad", state.roll_rad);
  requireFinite("state.pitch_rad", state.pitch_rad);
  requireFinite("state.yaw_rad", state.yaw_rad);
  requireFinite("state.yaw_rate_radps", state.yaw_rate_radps);
  state_ = state;
  state_.yaw_rad = wrapAngle(state.yaw_rad);
  acceleration_W_.setZero();
}

void DroneDynamics::setCommand(const CommandFractions& command) {
  requireFinite("command.linear_x", command.linear_x);
  requireFinite("command.linear_y", command.linear_y);
  requireFinite("command.linear_z", command.linear_z);
  requireFinite("command.angular_z", command.angular_z);
  if (command.isHover()) {
    setHover();
    return;
  }
  command_.linear_x = clampUnit(command.linear_x);
  command_.linear_y = clampUnit(command.linear_y);
  command_.linear_z = clampUnit(command.linear_z);
  command_.angular_z = clampUnit(command.angular_z);
  hover_ = false;
}

void DroneDynamics::setHover() {
  command_ = CommandFractions{};
  hover_ = true;
}

void DroneDynamics::setDisturbance(const Eigen::Vector3d& acceleration_W) {
  requireFinite("disturbance.acceleration_W", acceleration_W);
  disturbance_W_ = acceleration_W;
}

void DroneDynamics::step(double dt_s) {
  requirePositive("dt_s", dt_s);
  requireInRange("dt_s", dt_s, 0.0, kMaxStep_s);
  const int n = static_cast<int>(std::ceil(dt_s / kMaxSubStep_s));
  const double h = dt_s / n;
  for (int i = 0; i < n; ++i) subStep(h);
}

Eigen::Vector3d DroneDynamics::thrustTilt_W() const {
  // Horizontal part of the unit thrust vector, R_z(yaw) R_y(pitch) R_x(roll) e_z, REP-103 angles.
  const Eigen::Vector3d f_B(std::cos(state_.roll_rad) * std::sin(state_.pitch_rad), -std::sin(state_.roll_rad), 0.0);
  return bodyToWorld(f_B, state_.yaw_rad);
}

void DroneDynamics::subStep(double dt) {
  const double e_max = limits_.euler_angle_max_rad;
  const double c1 = params_.drag_per_s;
  const double c2 = params_.thrust_speed_mps;
  double pitch_target = 0.0;
  double roll_target = 0.0;
  double vz_target = 0.0;
  double yaw_rate_target = 0.0;
  if (hover_) {
    // Firmware hover: a velocity loop that brakes within the tilt limit, toward zero or, with the
    // optical flow's own error, toward a drift velocity.
    const Eigen::Vector3d drift_W(params_.hover_drift_mps * std::cos(params_.hover_drift_heading_rad),
                                  params_.hover_drift_mps * std::sin(params_.hover_drift_heading_rad), 0.0);
    // dv/dt = -k (v - v_drift) from dv/dt = c1 (c2 f - v): f = ((c1 - k) v + k v_drift) / (c1 c2).
    const double k = params_.hover_brake_per_s;
    const Eigen::Vector3d v_h(state_.velocity_W.x(), state_.velocity_W.y(), 0.0);
    const Eigen::Vector3d f_B = worldToBody(((c1 - k) * v_h + k * drift_W) / (c1 * c2), state_.yaw_rad);
    const double limit = std::sin(e_max);
    const double fy = std::max(-limit, std::min(limit, f_B.y()));
    roll_target = -std::asin(fy);
    pitch_target = std::max(-e_max, std::min(e_max, std::asin(std::max(-1.0, std::min(1.0, f_B.x() / std::cos(roll_target))))));
  } else {
    pitch_target = command_.linear_x * e_max;   // linear_x > 0: nose down, forward
    roll_target = -command_.linear_y * e_max;   // linear_y > 0: left side down, leftward
    vz_target = command_.linear_z * limits_.control_vz_max_mps;
    yaw_rate_target = command_.angular_z * limits_.control_yaw_radps;  // CCW positive
  }
  // A bad flat trim: the attitude loop holds every angle off by the trim, in hover as in flight.
  roll_target += params_.trim_roll_rad;
  pitch_target += params_.trim_pitch_rad;
  state_.roll_rad = lag(state_.roll_rad, roll_target, params_.tilt_time_constant_s, dt);
  state_.pitch_rad = lag(state_.pitch_rad, pitch_target, params_.tilt_time_constant_s, dt);
  state_.yaw_rate_radps = lag(state_.yaw_rate_radps, yaw_rate_target, params_.yaw_time_constant_s, dt);

  const Eigen::Vector3d f_W = thrustTilt_W();
  Eigen::Vector3d a;
  a.x() = c1 * (c2 * f_W.x() - state_.velocity_W.x());
  a.y() = c1 * (c2 * f_W.y() - state_.velocity_W.y());
  a.z() = params_.vertical_rate_per_s * (vz_target - state_.velocity_W.z());
  a += disturbance_W_;

  const Eigen::Vector3d v_old = state_.velocity_W;
  state_.velocity_W += a * dt;
  state_.position_W += 0.5 * (v_old + state_.velocity_W) * dt;
  state_.yaw_rad = wrapAngle(state_.yaw_rad + state_.yaw_rate_radps * dt);
  if (state_.position_W.z() < params_.ground_height_m) {
    state_.position_W.z() = params_.ground_height_m;
    if (state_.velocity_W.z() < 0.0) state_.velocity_W.z() = 0.0;
  }
  acceleration_W_ = a;
}

}  // namespace pf_tracker
