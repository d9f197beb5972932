#include "pf_tracker/core/mocap/body_filter.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pf_tracker {
namespace {

// A mocap driver sends unit quaternions; anything this far off is corrupt, not rounding.
constexpr double kQuaternionNormTolerance = 0.1;

Eigen::Quaterniond yawRotation(double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

}  // namespace

void BodyFilterConfig::validate() const {
  requirePositive("position_noise_m", position_noise_m);
  requirePositive("yaw_noise_rad", yaw_noise_rad);
  requirePositive("jerk_psd", jerk_psd);
  requirePositive("yaw_jerk_psd", yaw_jerk_psd);
  requirePositive("init_velocity_std_mps", init_velocity_std_mps);
  requirePositive("init_acceleration_std_mps2", init_acceleration_std_mps2);
  requirePositive("init_yaw_rate_std_radps", init_yaw_rate_std_radps);
  requirePositive("jump_gate_m", jump_gate_m);
  requireInRange("yaw_gate_rad", yaw_gate_rad, 1e-6, M_PI);
  requireInRange("jump_reset_count", jump_reset_count, 1, 1e6);
  requireInRange("frozen_after_identical", frozen_after_identical, 0, 1e6);
  requirePositive("stale_after_s", stale_after_s);
  requireInRange("min_samples", min_samples, 1, 1e6);
}

const char* toString(SampleStatus s) {
  switch (s) {
    case SampleStatus::kInitialized: return "initialized";
    case SampleStatus::kAccepted: return "accepted";
    case SampleStatus::kDuplicate: return "duplicate stamp";
    case SampleStatus::kOutOfOrder: return "out-of-order stamp";
    case SampleStatus::kJump: return "jump beyond gate";
    case SampleStatus::kInvalid: return "invalid (NaN/Inf or non-unit quaternion)";
    case SampleStatus::kFrozen: return "frozen (the same pose bit for bit)";
  }
  return "unknown";
}

double yawOf(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

BodyFilter::BodyFilter(const BodyFilterConfig& config) : config_(config) { config_.validate(); }

void BodyFilter::reset() {
  initialized_ = false;
  samples_since_init_ = 0;
  consecutive_jumps_ = 0;
  identical_repeats_ = 0;
  estimate_ = BodyEstimate();
}

bool BodyFilter::stale(double now_s) const {
  return !initialized_ || now_s - last_accepted_s_ > config_.stale_after_s;
}

double BodyFilter::age(double now_s) const {
  return initialized_ ? now_s - last_accepted_s_ : std::numeric_limits<double>::infinity();
}

void BodyFilter::initialize(double stamp_s, const Eigen::Vector3d& p, double yaw) {
  const double r = config_.position_noise_m * config_.position_noise_m;
  const double v0 = config_.init_velocity_std_mps, a0 = config_.init_acceleration_std_mps2;
  for (int i = 0; i < 3; ++i) {
    axes_[i].x << p[i], 0.0, 0.0;
    axes_[i].P = Eigen::Vector3d(r, v0 * v0, a0 * a0).asDiagonal();
  }
  const double ry = config_.yaw_noise_rad * config_.yaw_noise_rad;
  const double w0 = config_.init_yaw_rate_std_radps;
  yaw_.x << yaw, 0.0, 0.0;
  yaw_.P = Eigen::Vector3d(ry, w0 * w0, 10.0 * w0 * w0).asDiagonal();
  initialized_ = true;
  samples_since_init_ = 1;
  consecutive_jumps_ = 0;
  last_accepted_s_ = stamp_s;
  publishEstimate(stamp_s);
}

void BodyFilter::publishEstimate(double stamp_s) {
  BodyEstimate& e = estimate_;
  e.stamp_s = stamp_s;
  for (int i = 0; i < 3; ++i) {
    e.position_W[i] = axes_[i].x[0];
    e.velocity_W[i] = axes_[i].x[1];
    e.acceleration_W[i] = axes_[i].x[2];
    e.position_var_m2[i] = axes_[i].P(0, 0);
    e.velocity_var_m2ps2[i] = axes_[i].P(1, 1);
  }
  e.yaw_rad = wrapAngle(yaw_.x[0]);
  e.yaw_rate_radps = yaw_.x[1];
  e.yaw_var_rad2 = yaw_.P(0, 0);
  e.yaw_rate_var_rad2ps2 = yaw_.P(1, 1);
  e.orientation_W = (yawRotation(e.yaw_rad) * tilt_).normalized();
}

SampleStatus BodyFilter::update(double stamp_s, const Eigen::Vector3d& p_W, const Eigen::Quaterniond& q_in) {
  if (!std::isfinite(stamp_s) || !p_W.allFinite() || !q_in.coeffs().allFinite() ||
      std::abs(q_in.norm() - 1.0) > kQuaternionNormTolerance) {
    return SampleStatus::kInvalid;
  }
  const Eigen::Quaterniond q = q_in.normalized();
  const double yaw_meas = yawOf(q);
  const Eigen::Quaterniond tilt = yawRotation(-yaw_meas) * q;

  // Bitwise repeats of the raw pose (as received) with new stamps: a frozen stream, not a still body.
  Eigen::Matrix<double, 7, 1> raw;
  raw << p_W, q_in.coeffs();
  if (!initialized_) {
    last_raw_pose_ = raw;
    identical_repeats_ = 0;
    last_stamp_s_ = stamp_s;
    tilt_ = tilt;
    initialize(stamp_s, p_W, yaw_meas);
    return SampleStatus::kInitialized;
  }
  if (stamp_s == last_stamp_s_) return SampleStatus::kDuplicate;
  if (stamp_s < last_stamp_s_) return SampleStatus::kOutOfOrder;
  last_stamp_s_ = stamp_s;
  identical_repeats_ = raw == last_raw_pose_ ? identical_repeats_ + 1 : 0;
  last_raw_pose_ = raw;
  if (config_.frozen_after_identical > 0 && identical_repeats_ + 1 >= config_.frozen_after_identical) {
    return SampleStatus::kFrozen;  // does not refresh the stale timer
  }

  // After a gap the old velocity says nothing about the present: start over.
  if (stamp_s - last_accepted_s_ > config_.stale_after_s) {
    tilt_ = tilt;
    initialize(stamp_s, p_W, yaw_meas);
    return SampleStatus::kInitialized;
  }

  const double dt = stamp_s - last_accepted_s_;
  ConstantAccelerationAxis predicted[3] = {axes_[0], axes_[1], axes_[2]};
  ConstantAccelerationAxis predicted_yaw = yaw_;
  Eigen::Vector3d innovation;
  for (int i = 0; i < 3; ++i) {
    predicted[i].predict(dt, config_.jerk_psd);
    innovation[i] = p_W[i] - predicted[i].x[0];
  }
  predicted_yaw.predict(dt, config_.yaw_jerk_psd);
  const double yaw_innovation = wrapAngle(yaw_meas - predicted_yaw.x[0]);

  if (innovation.norm() > config_.jump_gate_m || std::abs(yaw_innovation) > config_.yaw_gate_rad) {
    // A marker swap or a reflection: ignore it, unless the body really moved (it stays there).
    if (++consecutive_jumps_ < config_.jump_reset_count) return SampleStatus::kJump;
    tilt_ = tilt;
    initialize(stamp_s, p_W, yaw_meas);
    return SampleStatus::kInitialized;
  }

  const double r = config_.position_noise_m * config_.position_noise_m;
  for (int i = 0; i < 3; ++i) {
    axes_[i] = predicted[i];
    axes_[i].correct(innovation[i], r);
  }
  yaw_ = predicted_yaw;
  yaw_.correct(yaw_innovation, config_.yaw_noise_rad * config_.yaw_noise_rad);
  // Keep the yaw state near (-pi, pi] so precision does not degrade after many turns.
  const double wrapped = wrapAngle(yaw_.x[0]);
  yaw_.x[0] = wrapped;
  tilt_ = tilt;
  consecutive_jumps_ = 0;
  ++samples_since_init_;
  last_accepted_s_ = stamp_s;
  publishEstimate(stamp_s);
  return SampleStatus::kAccepted;
}

BodyEstimate BodyFilter::predict(double t_s) const {
  BodyEstimate e = estimate_;
  if (!initialized_ || !(t_s > e.stamp_s)) return e;
  const double dt = t_s - e.stamp_s;
  for (int i = 0; i < 3; ++i) {
    ConstantAccelerationAxis a = axes_[i];
    a.predict(dt, config_.jerk_psd);
    e.position_W[i] = a.x[0];
    e.velocity_W[i] = a.x[1];
    e.acceleration_W[i] = a.x[2];
    e.position_var_m2[i] = a.P(0, 0);
    e.velocity_var_m2ps2[i] = a.P(1, 1);
  }
  ConstantAccelerationAxis y = yaw_;
  y.predict(dt, config_.yaw_jerk_psd);
  e.yaw_rad = wrapAngle(y.x[0]);
  e.yaw_rate_radps = y.x[1];
  e.yaw_var_rad2 = y.P(0, 0);
  e.yaw_rate_var_rad2ps2 = y.P(1, 1);
  e.orientation_W = (yawRotation(e.yaw_rad) * tilt_).normalized();
  e.stamp_s = t_s;
  return e;
}

void RateEstimator::add(double stamp_s) {
  stamps_.push_back(stamp_s);
  while (stamps_.size() > window_) stamps_.pop_front();
}

double RateEstimator::rateHz() const {
  if (stamps_.size() < 2) return 0.0;
  const double span = stamps_.back() - stamps_.front();
  return span > 0.0 ? static_cast<double>(stamps_.size() - 1) / span : 0.0;
}

void SampleCounters::count(SampleStatus s) {
  switch (s) {
    case SampleStatus::kInitialized: ++initialized; break;
    case SampleStatus::kAccepted: ++accepted; break;
    case SampleStatus::kDuplicate: ++duplicate; break;
    case SampleStatus::kOutOfOrder: ++out_of_order; break;
    case SampleStatus::kJump: ++jump; break;
    case SampleStatus::kInvalid: ++invalid; break;
    case SampleStatus::kFrozen: ++frozen; break;
  }
}

}  // namespace pf_tracker
