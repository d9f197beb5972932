// Field velocity -> AR.Drone command fractions.
//
// Sign conventions (ardrone_autonomy, DESIGN.md section 3): linear_x = forward tilt fraction
// (PCMD pitch = -linear_x), linear_y = leftward tilt fraction (PCMD roll = -linear_y). With REP-103
// angles (pitch > 0 nose down, roll > 0 right side down) the drone tilts to pitch = linear_x * e_max,
// roll = -linear_y * e_max, and the horizontal component of its unit thrust vector in the body frame is
//     f_B = (cos(roll) sin(pitch), -sin(roll)).
//
// `model` mapping, derivation. The identified horizontal dynamics (DESIGN.md section 5) are
//     dv/dt = c1 (c2 f - v),   df/dt = (f_cmd - f) / tau,   c1 = 0.58 1/s, c2 = 17.8 m/s, tau = 0.1 s,
// with f_cmd arriving after the command latency L. We want the velocity to follow the field's v_des as
// a first-order loop of bandwidth K:  dv/dt = K (v_des - v). Equating the two right-hand sides,
//     f = (c1 v + K (v_des - v)) / (c1 c2)
//       = v_des / c2                          <- drag feed-forward: the tilt that holds v_des against drag
//       + (K - c1) (v_des - v) / (c1 c2)      <- proportional correction (K > c1 speeds the drag's own loop up)
// The latency L and the tilt lag tau would eat the phase of a loop with K of several 1/s, so v is not the
// measured velocity but its prediction at the moment the new command takes effect: the mapping integrates
// the same model over [now, now + L] from the measured v, with the tilts it has itself sent during the
// last L (a Smith predictor; it is re-anchored on the measurement every step, so model errors do not
// accumulate). Finally f_B is turned into angles by inverting f_B above and into fractions by dividing
// by e_max. If a fraction exceeds 1 both horizontal fractions are scaled by the same factor (keeps the
// direction of flight). Vertical: dvz/dt = k (u_z vz_max - vz) settles at vz = u_z vz_max, so
// u_z = vz_des / vz_max; yaw: the firmware's rate loop gives rate = u_yaw * control_yaw.
#include "pf_tracker/core/control/command_mapping.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kPredictionStep_s = 0.002;
constexpr double kMaxEulerAngle_rad = 0.52;  // firmware range of control:euler_angle_max (30 deg)

struct Fractions2 {
  double x;
  double y;
  bool clamped;
};

// Scales (x, y) so that neither exceeds 1 in magnitude, keeping the ratio (direction).
Fractions2 clampKeepingDirection(double x, double y) {
  const double m = std::max(std::abs(x), std::abs(y));
  if (m <= 1.0) return {x, y, false};
  return {x / m, y / m, true};
}

double clampUnit(double u, bool* clamped) {
  if (u > 1.0 || u < -1.0) *clamped = true;
  return std::max(-1.0, std::min(1.0, u));
}

}  // namespace

void DroneLimits::validate() const {
  requirePositive("DroneLimits.euler_angle_max_rad", euler_angle_max_rad);
  requireInRange("DroneLimits.euler_angle_max_rad", euler_angle_max_rad, 0.0, kMaxEulerAngle_rad);
  requirePositive("DroneLimits.control_vz_max_mps", control_vz_max_mps);
  requirePositive("DroneLimits.control_yaw_radps", control_yaw_radps);
}

MappingKind parseMappingKind(const std::string& text) {
  if (text == "paper") return MappingKind::Paper;
  if (text == "model") return MappingKind::Model;
  throw std::invalid_argument("mapping must be 'paper' or 'model', got '" + text + "'");
}

const char* toString(MappingKind kind) { return kind == MappingKind::Paper ? "paper" : "model"; }

void MappingConfig::validate() const {
  limits.validate();
  requirePositive("MappingConfig.paper_tilt_per_mps", paper_tilt_per_mps);
  requirePositive("MappingConfig.paper_climb_per_mps", paper_climb_per_mps);
  requirePositive("MappingConfig.drag_per_s", drag_per_s);
  requirePositive("MappingConfig.thrust_speed_mps", thrust_speed_mps);
  requirePositive("MappingConfig.tilt_time_constant_s", tilt_time_constant_s);
  requirePositive("MappingConfig.vertical_rate_per_s", vertical_rate_per_s);
  requirePositive("MappingConfig.velocity_loop_gain_per_s", velocity_loop_gain_per_s);
  requireInRange("MappingConfig.prediction_horizon_s", prediction_horizon_s, 0.0, 1.0);
}

CommandMapper::CommandMapper(const MappingConfig& config) : config_(config) { config_.validate(); }

void CommandMapper::reset() {
  history_.clear();
  tilt_state_W_.setZero();
  has_last_ = false;
}

MappingOutput CommandMapper::map(const MappingInput& in) {
  // Validate everything before touching any state: a bad input produces no command.
  requireFinite("input.velocity_command_W", in.velocity_command_W);
  requireFinite("input.yaw_rate_command_radps", in.yaw_rate_command_radps);
  requireFinite("input.velocity_W", in.velocity_W);
  requireFinite("input.yaw_rad", in.yaw_rad);
  requireFinite("input.stamp_s", in.stamp_s);
  if (has_last_ && in.stamp_s < last_stamp_s_) {
    std::ostringstream msg;
    msg << "input.stamp_s must not go backwards (last " << last_stamp_s_ << "), got " << in.stamp_s;
    throw std::invalid_argument(msg.str());
  }

  const DroneLimits& lim = config_.limits;
  MappingOutput out;
  out.velocity_command_B = worldToBody(in.velocity_command_W, in.yaw_rad);
  out.command.angular_z = clampUnit(in.yaw_rate_command_radps / lim.control_yaw_radps, &out.clamped);

  if (config_.kind == MappingKind::Paper) {
    // The paper's Matlab set-up: body-frame velocity times a constant, straight into tilt fractions.
    const Fractions2 f = clampKeepingDirection(config_.paper_tilt_per_mps * out.velocity_command_B.x(),
                                               config_.paper_tilt_per_mps * out.velocity_command_B.y());
    out.command.linear_x = f.x;
    out.command.linear_y = f.y;
    out.clamped = out.clamped || f.clamped;
    out.command.linear_z = clampUnit(config_.paper_climb_per_mps * in.velocity_command_W.z(), &out.clamped);
    out.predicted_velocity_W = in.velocity_W;
    return out;
  }

  // ---- model ----
  const double c1 = config_.drag_per_s;
  const double c2 = config_.thrust_speed_mps;
  const double tau = config_.tilt_time_constant_s;
  const double horizon = config_.prediction_horizon_s;
  // Tilt that acts at time t: the one sent at t - horizon (zero before the first one after reset).
  auto appliedAt = [&](double t) -> Eigen::Vector2d {
    Eigen::Vector2d f = Eigen::Vector2d::Zero();
    for (const Sent& s : history_) {
      if (s.stamp_s <= t - horizon + 1e-12) f = s.tilt_W;
      else break;
    }
    return f;
  };
  auto stepTilt = [&](Eigen::Vector2d* f, const Eigen::Vector2d& target, double dt) {
    *f += (target - *f) * (1.0 - std::exp(-dt / tau));
  };

  // 1. Bring the modelled (lagged) tilt from the last step to now.
  if (has_last_) {
    double t = last_stamp_s_;
    const double gap = in.stamp_s - last_stamp_s_;
    if (gap > 20.0 * tau) {
      tilt_state_W_ = appliedAt(in.stamp_s);
    } else {
      while (t < in.stamp_s - 1e-12) {
        const double dt = std::min(kPredictionStep_s, in.stamp_s - t);
        stepTilt(&tilt_state_W_, appliedAt(t), dt);
        t += dt;
      }
    }
  }

  // 2. Predict the velocity when the command sent now takes effect.
  Eigen::Vector2d v = in.velocity_W.head<2>();
  Eigen::Vector2d f = tilt_state_W_;
  for (double t = in.stamp_s; t < in.stamp_s + horizon - 1e-12;) {
    const double dt = std::min(kPredictionStep_s, in.stamp_s + horizon - t);
    const Eigen::Vector2d target = appliedAt(t);
    v += dt * c1 * (c2 * f - v);
    stepTilt(&f, target, dt);
    t += dt;
  }
  out.predicted_velocity_W << v, in.velocity_W.z();

  // 3. Inner loop with drag feed-forward (derivation above).
  const Eigen::Vector2d v_des = in.velocity_command_W.head<2>();
  const Eigen::Vector2d f_W = (c1 * v + config_.velocity_loop_gain_per_s * (v_des - v)) / (c1 * c2);
  Eigen::Vector3d f_B = worldToBody(Eigen::Vector3d(f_W.x(), f_W.y(), 0.0), in.yaw_rad);

  // 4. Invert f_B = (cos(roll) sin(pitch), -sin(roll)) and divide by e_max. A request beyond the tilt
  // limit is first scaled down as a vector (so the direction of flight is kept), then the fractions
  // are clamped together (the cos(roll) factor can push pitch a hair past the limit).
  const double e_max = lim.euler_angle_max_rad;
  const double f_limit = std::sin(e_max);
  const double f_peak = std::max(std::abs(f_B.x()), std::abs(f_B.y()));
  if (f_peak > f_limit) {
    f_B *= f_limit / f_peak;
    out.clamped = true;
  }
  const double roll = -std::asin(std::max(-1.0, std::min(1.0, f_B.y())));
  const double pitch = std::asin(std::max(-1.0, std::min(1.0, f_B.x() / std::cos(roll))));
  const Fractions2 frac = clampKeepingDirection(pitch / e_max, -roll / e_max);
  out.command.linear_x = frac.x;
  out.command.linear_y = frac.y;
  out.clamped = out.clamped || frac.clamped;
  out.command.linear_z = clampUnit(in.velocity_command_W.z() / lim.control_vz_max_mps, &out.clamped);

  // 5. Remember the tilt actually sent (after the clamp), in the world frame.
  const double sent_pitch = out.command.linear_x * e_max;
  const double sent_roll = -out.command.linear_y * e_max;
  const Eigen::Vector3d sent_B(std::cos(sent_roll) * std::sin(sent_pitch), -std::sin(sent_roll), 0.0);
  const Eigen::Vector3d sent_W = bodyToWorld(sent_B, in.yaw_rad);
  history_.push_back({in.stamp_s, sent_W.head<2>()});
  // Keep the newest entry at or before now - horizon (it is still acting) and everything after it.
  const double cutoff = in.stamp_s - horizon;
  std::size_t first_needed = 0;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    if (history_[i].stamp_s <= cutoff) first_needed = i;
  }
  history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(first_needed));
  last_stamp_s_ = in.stamp_s;
  has_last_ = true;
  return out;
}

}  // namespace pf_tracker
