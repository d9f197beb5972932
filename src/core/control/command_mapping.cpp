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
constexpr double kMaxEulerAngle_rad = 0.52;
constexpr double kMaxMeasurementAge_s = 1.0;  // the bound on input.measurement_age_s  // firmware range of control:euler_angle_max (30 deg)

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
  requireNonNegative("MappingConfig.velocity_loop_lag_product", velocity_loop_lag_product);
  requireInRange("MappingConfig.approach_tilt_credit", approach_tilt_credit, 0.0, 1.0);
  requirePositive("MappingConfig.velocity_loop_gain_min_per_s", velocity_loop_gain_min_per_s);
  requireInRange("MappingConfig.prediction_horizon_s", prediction_horizon_s, 0.0, 1.0);
  requireInRange("MappingConfig.identify_min_confidence", identify_min_confidence, 0.0, 1.0);
  requireInRange("MappingConfig.identify_release_confidence", identify_release_confidence, 0.0,
                 identify_min_confidence);
  requireInRange("MappingConfig.trim_time_constant_s", trim_time_constant_s, 0.05, 100.0);
  requireInRange("MappingConfig.trim_max_rad", trim_max_rad, 0.0, 0.2);
  if (identify) identifierConfigFor(*this).validate();
}

PlantIdentifierConfig identifierConfigFor(const MappingConfig& config) {
  PlantIdentifierConfig c = config.identifier;
  c.nominal_drag_per_s = config.drag_per_s;
  c.nominal_thrust_speed_mps = config.thrust_speed_mps;
  c.tilt_time_constant_s = config.tilt_time_constant_s;
  return c;
}

CommandMapper::CommandMapper(const MappingConfig& config) : config_(config) {
  config_.validate();
  if (config_.identify) identifier_.emplace(identifierConfigFor(config_));
}

void CommandMapper::reset() {
  history_.clear();
  tilt_state_W_.setZero();
  has_last_ = false;
  last_clamped_ = false;
  if (identifier_) identifier_->resetData();
  last_identifier_velocity_s_ = -1e300;
}

void CommandMapper::resetDisturbance() { bias_B_.setZero(); }

void CommandMapper::setTiltLimit(double euler_angle_max_rad) {
  DroneLimits limits = config_.limits;
  limits.euler_angle_max_rad = euler_angle_max_rad;
  limits.validate();
  config_.limits = limits;
  reset();
}

PlantEstimate CommandMapper::estimate() const { return identifier_ ? identifier_->estimate() : PlantEstimate(); }

double CommandMapper::authorityRatio() const {
  const MappingModel m = activeModel();
  return m.drag_per_s * m.thrust_speed_mps / (config_.drag_per_s * config_.thrust_speed_mps);
}

double CommandMapper::approachAuthorityRatio() const {
  const double tilt_gain = std::sin(config_.limits.euler_angle_max_rad) / std::sin(DroneLimits().euler_angle_max_rad);
  return authorityRatio() * std::pow(tilt_gain, config_.approach_tilt_credit);
}

bool identifiedModelInUse(bool was_in_use, const PlantEstimate& e, double min_confidence, double release_confidence) {
  if (!e.valid) return false;
  return e.confidence >= min_confidence || (was_in_use && e.confidence >= release_confidence);
}

double tiltLimitForNominalAuthority(double nominal_limit_rad, double authority_ratio, double firmware_max_rad) {
  requirePositive("nominal_limit_rad", nominal_limit_rad);
  requirePositive("authority_ratio", authority_ratio);
  requirePositive("firmware_max_rad", firmware_max_rad);
  if (nominal_limit_rad >= firmware_max_rad) return nominal_limit_rad;
  if (authority_ratio >= 1.0) return nominal_limit_rad;
  const double wanted = std::sin(nominal_limit_rad) / authority_ratio;
  if (wanted >= std::sin(firmware_max_rad)) return firmware_max_rad;
  return std::asin(wanted);
}

bool tiltLimitRaiseWorthwhile(double current_rad, double wanted_rad, double min_gain) {
  requirePositive("current_rad", current_rad);
  requirePositive("wanted_rad", wanted_rad);
  requireNonNegative("min_gain", min_gain);
  return std::sin(wanted_rad) > (1.0 + min_gain) * std::sin(current_rad);
}

MappingModel CommandMapper::activeModel() const {
  MappingModel m;
  m.drag_per_s = config_.drag_per_s;
  m.thrust_speed_mps = config_.thrust_speed_mps;
  m.latency_s = config_.prediction_horizon_s;
  m.tilt_time_constant_s = config_.tilt_time_constant_s;
  if (identifier_) {
    const PlantEstimate& e = identifier_->estimate();
    // Bounded (valid = inside the identifier's bounds) and confident, or not at all.
    if (e.valid && (e.confidence >= config_.identify_min_confidence || estimate_in_use_)) {
      m.drag_per_s = e.drag_per_s;
      m.thrust_speed_mps = e.thrust_speed_mps;
      m.latency_s = e.delay_s;
      m.tilt_time_constant_s = e.tilt_time_constant_s > 0.0 ? e.tilt_time_constant_s : config_.tilt_time_constant_s;
      m.identified = true;
    }
  }
  return m;
}

namespace {

// The commands in effect at increasing times t (the one sent at or before t - latency), without
// rescanning the history from the start for every step of an integration.
template <class SentT>
class AppliedCursor {
 public:
  AppliedCursor(const std::vector<SentT>& history, double latency_s) : h_(history), latency_s_(latency_s) {}
  // Index of the command acting at t (-1: none yet). t must not decrease between calls.
  int at(double t) {
    while (next_ < h_.size() && h_[next_].stamp_s <= t - latency_s_ + 1e-12) ++next_;
    return static_cast<int>(next_) - 1;
  }

 private:
  const std::vector<SentT>& h_;
  double latency_s_;
  std::size_t next_ = 0;
};

Eigen::Vector2d rotate2(const Eigen::Vector2d& v, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return Eigen::Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

}  // namespace

CommandMapper::Rollout CommandMapper::rollout(const MappingModel& m, bool with_dynamics, Eigen::Vector2d v,
                                              Eigen::Vector2d f, double yaw_rad, const Eigen::Vector2d& bias_W,
                                              double from_s, double to_s) const {
  Rollout r;
  AppliedCursor<Sent> applied(history_, m.latency_s);
  const double lag = m.tilt_time_constant_s;
  for (double t = from_s; t < to_s - 1e-12;) {
    const double dt = std::min(kPredictionStep_s, to_s - t);
    const int i = applied.at(t);
    if (with_dynamics) {
      v += dt * (m.drag_per_s * (m.thrust_speed_mps * f - v) + bias_W);
      const Eigen::Vector2d target = i < 0 ? Eigen::Vector2d::Zero() : history_[i].tilt_W;
      f += (target - f) * (1.0 - std::exp(-dt / lag));
    }
    r.displacement_W += dt * v;
    if (i >= 0) yaw_rad += dt * history_[i].yaw_rate_radps;
    t += dt;
  }
  r.velocity_W = v;
  r.tilt_W = f;
  r.yaw_rad = yaw_rad;
  return r;
}

Eigen::Vector2d CommandMapper::tiltAt(const MappingModel& m, double measured_at, Eigen::Vector2d* predicted_velocity_W,
                                      const Eigen::Vector2d& bias_W) const {
  *predicted_velocity_W = last_velocity_W_;
  if (!has_last_) return tilt_state_W_;
  const double gap = measured_at - last_measurement_s_;
  if (gap > 20.0 * m.tilt_time_constant_s) {
    AppliedCursor<Sent> applied(history_, m.latency_s);
    const int i = applied.at(measured_at);
    return i < 0 ? Eigen::Vector2d::Zero() : history_[i].tilt_W;
  }
  if (gap <= 0.0) return tilt_state_W_;
  const Rollout r = rollout(m, true, last_velocity_W_, tilt_state_W_, 0.0, bias_W, last_measurement_s_, measured_at);
  *predicted_velocity_W = r.velocity_W;
  return r.tilt_W;
}

namespace {
void validateInput(const MappingInput& in, bool has_last, double last_stamp_s) {
  requireFinite("input.velocity_command_W", in.velocity_command_W);
  requireFinite("input.yaw_rate_command_radps", in.yaw_rate_command_radps);
  requireFinite("input.velocity_W", in.velocity_W);
  requireFinite("input.yaw_rad", in.yaw_rad);
  requireFinite("input.stamp_s", in.stamp_s);
  requireInRange("input.measurement_age_s", in.measurement_age_s, 0.0, kMaxMeasurementAge_s);
  if (has_last && in.stamp_s < last_stamp_s) {
    std::ostringstream msg;
    msg << "input.stamp_s must not go backwards (last " << last_stamp_s << "), got " << in.stamp_s;
    throw std::invalid_argument(msg.str());
  }
}
}  // namespace

MappingPrediction CommandMapper::predict(const MappingInput& in) const {
  validateInput(in, has_last_, last_stamp_s_);
  MappingPrediction p;
  p.velocity_W = in.velocity_W;
  if (config_.kind != MappingKind::Model || !config_.predict_position) return p;
  const MappingModel m = activeModel();
  const Eigen::Vector2d bias_W =
      config_.trim_compensation ? rotate2(bias_B_, in.yaw_rad) : Eigen::Vector2d::Zero();
  const double measured_at = in.stamp_s - in.measurement_age_s;
  Eigen::Vector2d unused;
  const Eigen::Vector2d f = tiltAt(m, measured_at, &unused, bias_W);
  const Rollout r = rollout(m, true, in.velocity_W.head<2>(), f, in.yaw_rad, bias_W, measured_at, in.stamp_s + m.latency_s);
  p.horizon_s = in.stamp_s + m.latency_s - measured_at;
  p.displacement_W << r.displacement_W, in.velocity_W.z() * p.horizon_s;
  p.velocity_W << r.velocity_W, in.velocity_W.z();
  return p;
}

MappingOutput CommandMapper::map(const MappingInput& in) {
  // Validate everything before touching any state: a bad input produces no command.
  validateInput(in, has_last_, last_stamp_s_);

  const DroneLimits& lim = config_.limits;
  const bool model_kind = config_.kind == MappingKind::Model;
  const bool use_bias = model_kind ? config_.trim_compensation : config_.paper_trim;
  MappingOutput out;
  out.model = activeModel();
  const double c1 = out.model.drag_per_s;
  const double c2 = out.model.thrust_speed_mps;
  const double tau = out.model.tilt_time_constant_s;
  const double latency = out.model.latency_s;
  const double age = in.measurement_age_s;
  const Eigen::Vector2d v_meas = in.velocity_W.head<2>();

  // 1. Bring the modelled (lagged) tilt from the last measurement's stamp to this one's (now - age)
  // and, along it, predict the velocity from the last measurement: the difference to this measurement
  // is the unmodelled acceleration the bias estimate integrates (a disturbance observer; body frame,
  // since a flat trim turns with the drone). On measurement stamps, so that a mocap age does not shift
  // the tilts against the velocities they produced.
  const double measured_at = in.stamp_s - age;
  if (has_last_) {
    const double gap = measured_at - last_measurement_s_;
    Eigen::Vector2d v_predicted;
    tilt_state_W_ = tiltAt(out.model, measured_at, &v_predicted,
                           use_bias ? rotate2(bias_B_, in.yaw_rad) : Eigen::Vector2d::Zero());
    // Anti-windup: no update while the last command was clamped (the bias would be asked for tilt
    // the drone cannot give) or after a gap the observer cannot bridge.
    if (gap > 0.0 && gap <= 20.0 * tau && use_bias && !last_clamped_ && gap < 0.5) {
      bias_B_ += rotate2(v_meas - v_predicted, -in.yaw_rad) / config_.trim_time_constant_s;
      const double n = bias_B_.norm();
      const double bound = c1 * c2 * std::sin(config_.trim_max_rad);
      if (n > bound) bias_B_ *= bound / n;
    }
  }
  const Eigen::Vector2d bias_W = use_bias ? rotate2(bias_B_, in.yaw_rad) : Eigen::Vector2d::Zero();
  out.model.bias_mps2_W = bias_W;

  // 2. Predict velocity and heading at the moment the command sent now takes effect: from the
  // measurement's stamp (now - age) to now + latency.
  const Rollout ahead = rollout(out.model, model_kind, v_meas, tilt_state_W_, in.yaw_rad, bias_W, measured_at,
                                in.stamp_s + latency);
  const Eigen::Vector2d v = ahead.velocity_W;
  // The tilt follows a body-frame command with the lag tau, so under a steady turn the thrust
  // direction lags by yaw rate x tau: the heading that matters is the one a tau later still.
  double yaw_pred = ahead.yaw_rad + tau * in.yaw_rate_command_radps;
  yaw_pred = wrapAngle(yaw_pred);
  const double yaw_cmd = model_kind && config_.heading_prediction ? yaw_pred : in.yaw_rad;
  out.model.predicted_yaw_rad = yaw_cmd;
  out.velocity_command_B = worldToBody(in.velocity_command_W, yaw_cmd);
  out.command.angular_z = clampUnit(in.yaw_rate_command_radps / lim.control_yaw_radps, &out.clamped);
  const double e_max = lim.euler_angle_max_rad;

  if (!model_kind) {
    // The paper's Matlab set-up: body-frame velocity times a constant, straight into tilt fractions;
    // with paper_trim the bias estimate is cancelled as a tilt offset (-b / (c1 c2), small angles).
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();
    if (use_bias) offset = rotate2(-bias_W / (c1 * c2), -in.yaw_rad) / e_max;
    const Fractions2 fr = clampKeepingDirection(config_.paper_tilt_per_mps * out.velocity_command_B.x() + offset.x(),
                                                config_.paper_tilt_per_mps * out.velocity_command_B.y() + offset.y());
    out.command.linear_x = fr.x;
    out.command.linear_y = fr.y;
    out.clamped = out.clamped || fr.clamped;
    out.command.linear_z = clampUnit(config_.paper_climb_per_mps * in.velocity_command_W.z(), &out.clamped);
    out.predicted_velocity_W = in.velocity_W;
  } else {
    out.predicted_velocity_W << v, in.velocity_W.z();

    // 3. Inner loop with drag feed-forward (derivation above), the bias cancelled.
    const Eigen::Vector2d v_des = in.velocity_command_W.head<2>();
    const double gain =
        config_.velocity_loop_lag_product > 0.0
            ? std::min(config_.velocity_loop_gain_per_s,
                       std::max(config_.velocity_loop_gain_min_per_s, config_.velocity_loop_lag_product / tau))
            : config_.velocity_loop_gain_per_s;
    out.model.velocity_loop_gain_per_s = gain;
    // The trim acts in the body frame, with the heading the drone has when it flies this command: its
    // cancellation turns with yaw_cmd, as the command does (with the present heading, a drone turning
    // at 0.9 rad/s past experiment 2's obstacle cancelled a 2 deg trim ~15 deg off).
    // In the body frame the trim's cancellation is a constant offset (bias_B_ / c1 c2).
    const Eigen::Vector2d flight_W = (c1 * v + gain * (v_des - v)) / (c1 * c2);
    const Eigen::Vector2d flight_B = rotate2(flight_W, -yaw_cmd);
    const Eigen::Vector2d trim_B = use_bias ? Eigen::Vector2d(-bias_B_ / (c1 * c2)) : Eigen::Vector2d::Zero();

    // 4. Invert f_B = (cos(roll) sin(pitch), -sin(roll)) and divide by e_max. A request beyond the tilt
    // limit is first scaled down as a vector (so the direction of flight is kept), then the fractions
    // are clamped together (the cos(roll) factor can push pitch a hair past the limit). Only the
    // flight part is scaled, the trim's cancellation is kept whole: scaled with it, the trim bent
    // the path at full tilt (a 2 deg roll trim drifted experiment 2's drone 0.14 m/s toward the
    // side away from its chosen pass while it accelerated at full pitch).
    const double f_limit = std::sin(e_max);
    double scale = 1.0;
    for (int axis = 0; axis < 2; ++axis) {
      const double want = trim_B[axis] + flight_B[axis];
      if (std::abs(want) <= f_limit) continue;
      // |trim + s flight| <= limit on this axis; the trim alone is far inside it (trim_max_rad).
      const double room = (want > 0.0 ? f_limit - trim_B[axis] : f_limit + trim_B[axis]);
      scale = std::min(scale, std::max(0.0, room / std::abs(flight_B[axis])));
    }
    if (scale < 1.0) out.clamped = true;
    const Eigen::Vector2d f_B2 = trim_B + scale * flight_B;
    Eigen::Vector3d f_B(f_B2.x(), f_B2.y(), 0.0);
    const double roll = -std::asin(std::max(-1.0, std::min(1.0, f_B.y())));
    const double pitch = std::asin(std::max(-1.0, std::min(1.0, f_B.x() / std::cos(roll))));
    const Fractions2 frac = clampKeepingDirection(pitch / e_max, -roll / e_max);
    out.command.linear_x = frac.x;
    out.command.linear_y = frac.y;
    out.clamped = out.clamped || frac.clamped;
    out.command.linear_z = clampUnit(in.velocity_command_W.z() / lim.control_vz_max_mps, &out.clamped);
  }

  // 5. Remember the tilt actually sent (after the clamp), in the world frame at the heading it will
  // be flown with, and the yaw rate; feed the identifier the command and the measurement.
  const double sent_pitch = out.command.linear_x * e_max;
  const double sent_roll = -out.command.linear_y * e_max;
  const Eigen::Vector3d sent_B(std::cos(sent_roll) * std::sin(sent_pitch), -std::sin(sent_roll), 0.0);
  const Eigen::Vector3d sent_W = bodyToWorld(sent_B, yaw_cmd);
  history_.push_back({in.stamp_s, sent_W.head<2>(), out.command.angular_z * lim.control_yaw_radps});
  if (identifier_) {
    identifier_->addCommand(in.stamp_s, sent_B.head<2>());
    if (measured_at > last_identifier_velocity_s_) {
      identifier_->addVelocity(measured_at, v_meas, in.yaw_rad);
      last_identifier_velocity_s_ = measured_at;
    }
    out.estimate = identifier_->estimate();
    estimate_in_use_ = identifiedModelInUse(estimate_in_use_, out.estimate, config_.identify_min_confidence,
                                            config_.identify_release_confidence);
  }
  // Keep the newest entry at or before the oldest time a prediction can start from, minus the longest
  // latency a model can have, and everything after it.
  double max_latency = config_.prediction_horizon_s;
  if (identifier_) {
    for (double d : identifier_->config().delays_s) max_latency = std::max(max_latency, d);
  }
  const double cutoff = in.stamp_s - kMaxMeasurementAge_s - max_latency;
  std::size_t first_needed = 0;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    if (history_[i].stamp_s <= cutoff) first_needed = i;
    else break;
  }
  history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(first_needed));
  last_stamp_s_ = in.stamp_s;
  last_velocity_W_ = v_meas;
  if (!has_last_ || measured_at > last_measurement_s_) last_measurement_s_ = measured_at;
  last_clamped_ = out.clamped;
  has_last_ = true;
  return out;
}

double CommandMapper::approachAuthorityRatio(const Eigen::Vector2d& toward_W, double yaw_rad) const {
  const double ratio = approachAuthorityRatio();
  const bool estimating = config_.kind == MappingKind::Model ? config_.trim_compensation : config_.paper_trim;
  const double way = toward_W.norm();
  if (!config_.approach_counts_trim || !estimating || !(way > 1e-9) || !std::isfinite(yaw_rad)) return ratio;
  // Braking toward -way, the thrust must also cancel the bias: its share along the way is what the
  // trim pushing toward the goal takes from the full-tilt deceleration.
  const MappingModel m = activeModel();
  const double full_tilt_mps2 = m.drag_per_s * m.thrust_speed_mps * std::sin(config_.limits.euler_angle_max_rad);
  const double pushing = std::max(0.0, rotate2(bias_B_, yaw_rad).dot(toward_W / way));
  return ratio * std::clamp(1.0 - pushing / full_tilt_mps2, 0.5, 1.0);
}

}  // namespace pf_tracker
