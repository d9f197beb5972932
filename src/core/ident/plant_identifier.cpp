#include "pf_tracker/core/ident/plant_identifier.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>

#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {

namespace {
// Initial covariance: the prior (nominal) is weak.
constexpr double kInitialCovariance = 1.0e4;
// Grid of the lagged command [s]: fine against the 0.1 s windows and the lag.
constexpr double kLagGrid_s = 0.005;

double smallestEigenvalue(const Eigen::Matrix4d& symmetric) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(symmetric, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}
}  // namespace

void PlantIdentifierConfig::validate() const {
  requirePositive("PlantIdentifierConfig.nominal_drag_per_s", nominal_drag_per_s);
  requirePositive("PlantIdentifierConfig.nominal_thrust_speed_mps", nominal_thrust_speed_mps);
  if (delays_s.empty()) throw std::invalid_argument("PlantIdentifierConfig.delays_s must not be empty");
  for (std::size_t i = 0; i < delays_s.size(); ++i) {
    requireInRange("PlantIdentifierConfig.delays_s[" + std::to_string(i) + "]", delays_s[i], 0.0, 1.0);
  }
  requireInRange("PlantIdentifierConfig.window_s", window_s, 0.01, 1.0);
  requireInRange("PlantIdentifierConfig.tilt_time_constant_s", tilt_time_constant_s, 0.0, 1.0);
  for (std::size_t i = 0; i < tilt_candidates_s.size(); ++i) {
    requireInRange("PlantIdentifierConfig.tilt_candidates_s[" + std::to_string(i) + "]", tilt_candidates_s[i], 0.0, 1.0);
  }
  requireInRange("PlantIdentifierConfig.forgetting", forgetting, 0.5, 1.0);
  requirePositive("PlantIdentifierConfig.info_window_s", info_window_s);
  requirePositive("PlantIdentifierConfig.min_excitation", min_excitation);
  requirePositive("PlantIdentifierConfig.bound_low", bound_low);
  if (min_updates < 0) throw std::invalid_argument("PlantIdentifierConfig.min_updates must be >= 0");
  requireNonNegative("PlantIdentifierConfig.velocity_filter_jerk_psd", velocity_filter_jerk_psd);
  requirePositive("PlantIdentifierConfig.velocity_filter_noise_m", velocity_filter_noise_m);
  requirePositive("PlantIdentifierConfig.velocity_filter_init_velocity_std_mps", velocity_filter_init_velocity_std_mps);
  requirePositive("PlantIdentifierConfig.velocity_filter_init_acceleration_std_mps2",
                  velocity_filter_init_acceleration_std_mps2);
  if (!(bound_high > bound_low && bound_low <= 1.0 && bound_high >= 1.0)) {
    throw std::invalid_argument("PlantIdentifierConfig: bounds must satisfy bound_low <= 1 <= bound_high, got [" +
                                std::to_string(bound_low) + ", " + std::to_string(bound_high) + "]");
  }
}

PlantIdentifier::PlantIdentifier(const PlantIdentifierConfig& config) : config_(config) {
  config_.validate();
  const double c1 = config_.nominal_drag_per_s, c2 = config_.nominal_thrust_speed_mps;
  lags_ = config_.tilt_candidates_s.empty() ? std::vector<double>{config_.tilt_time_constant_s}
                                            : config_.tilt_candidates_s;
  lagged_.resize(lags_.size());
  if (filteringCommands()) command_filters_.resize(lags_.size());
  for (std::size_t l = 0; l < lags_.size(); ++l) {
    for (double d : config_.delays_s) {
      Candidate c;
      c.delay_s = d;
      c.lag = l;
      c.theta << c1 * c2, c1, 0.0, 0.0;
      c.P = Eigen::Matrix4d::Identity() * kInitialCovariance;
      bank_.push_back(c);
    }
  }
  estimate_.tilt_time_constant_s = lags_.front();
  estimate_.drag_per_s = c1;
  estimate_.thrust_speed_mps = c2;
  estimate_.delay_s = config_.delays_s.front();
}

void PlantIdentifier::addCommand(double stamp_s, const Eigen::Vector2d& f_B) {
  requireFinite("PlantIdentifier command stamp", stamp_s);
  if (!f_B.allFinite()) throw std::invalid_argument("PlantIdentifier command thrust_tilt_B must be finite");
  if (stamp_s < last_command_s_) {
    throw std::invalid_argument("PlantIdentifier command stamp went backwards (" + std::to_string(stamp_s) + " < " +
                                std::to_string(last_command_s_) + ")");
  }
  last_command_s_ = stamp_s;
  commands_.emplace_back(stamp_s, f_B);
  // Keep what the longest delay and one window need.
  const double keep_s = *std::max_element(config_.delays_s.begin(), config_.delays_s.end()) + 2.0 * config_.window_s + 0.5;
  while (commands_.size() > 2 && commands_[1].first < stamp_s - keep_s) commands_.pop_front();
  for (auto& lagged : lagged_) {
    while (lagged.size() > 2 && lagged[1].first < stamp_s - keep_s) lagged.pop_front();
  }
  for (auto& cf : command_filters_) {
    while (cf.out.size() > 2 && cf.out[1].first < stamp_s - keep_s) cf.out.pop_front();
  }
}

void PlantIdentifier::filterCommands(double stamp_s, double yaw_rad) {
  if (commands_.empty()) return;
  extendLag(stamp_s);
  if (filter_has_yaw_ && stamp_s > filter_last_yaw_s_) {
    filter_yaw_rate_radps_ = std::remainder(yaw_rad - filter_last_yaw_rad_, 2.0 * M_PI) / (stamp_s - filter_last_yaw_s_);
  }
  filter_has_yaw_ = true;
  filter_last_yaw_s_ = stamp_s;
  filter_last_yaw_rad_ = yaw_rad;
  // A body-frame command sent at t acts at t + delay, with the heading the drone has then: turned with
  // the heading at its integration (this sample) instead, a drone turning at 0.5 rad/s misdirected it
  // by 3 deg per 0.1 s of delay, and experiment 2's obstacle pass (fast turns at 2.5 m/s) ended with
  // c1 +5 % (median; within 10 % in 185 of 216 sweep runs, 215 with this). The heading then is
  // predicted from this one, the turn rate, and the delay estimated so far.
  const double acting_delay_s = estimate_.delay_s;
  const double r = config_.velocity_filter_noise_m * config_.velocity_filter_noise_m;
  for (std::size_t l = 0; l < lags_.size(); ++l) {
    CommandFilter& cf = command_filters_[l];
    const auto& lagged = lagged_[l];
    if (!cf.started) cf.integrated_to_s = std::max(lagged.front().first, stamp_s - kLagGrid_s);
    // The lagged command's integral, world frame at the current heading (it turns slowly against the
    // filter's bandwidth), on the lag grid up to this sample.
    Eigen::Vector2d f_W = Eigen::Vector2d::Zero();
    auto it = lagged.end();
    while (it != lagged.begin() && std::prev(it)->first > cf.integrated_to_s + 1e-12) --it;
    for (; it != lagged.end() && it->first <= stamp_s + 1e-12; ++it) {
      const double psi = yaw_rad + filter_yaw_rate_radps_ * (it->first + acting_delay_s - stamp_s);
      const double c = std::cos(psi), s = std::sin(psi);
      f_W = Eigen::Vector2d(c * it->second.x() - s * it->second.y(), s * it->second.x() + c * it->second.y());
      cf.integral_W += (it->first - cf.integrated_to_s) * f_W;
      cf.integrated_to_s = it->first;
    }
    if (!cf.started) {
      // As the mocap's filter after a while at rest: the rate is the command (the steady state).
      for (int i = 0; i < 2; ++i) {
        cf.axis[i].x << cf.integral_W[i], f_W[i], 0.0;
        const double v0 = config_.velocity_filter_init_velocity_std_mps;
        const double a0 = config_.velocity_filter_init_acceleration_std_mps2;
        cf.axis[i].P = Eigen::Vector3d(r, v0 * v0, a0 * a0).asDiagonal();
      }
      cf.started = true;
    } else {
      const double dt = stamp_s - cf.last_sample_s;
      if (dt <= 0.0) continue;
      for (int i = 0; i < 2; ++i) {
        cf.axis[i].predict(dt, config_.velocity_filter_jerk_psd);
        cf.axis[i].correct(cf.integral_W[i] - cf.axis[i].x[0], r);
      }
    }
    cf.last_sample_s = stamp_s;
    cf.out.emplace_back(stamp_s, Eigen::Vector2d(cf.axis[0].x[1], cf.axis[1].x[1]));
  }
}

Eigen::Vector2d PlantIdentifier::commandAt(double t_s) const {
  Eigen::Vector2d f = commands_.front().second;
  for (const auto& c : commands_) {
    if (c.first > t_s) break;
    f = c.second;
  }
  return f;
}

// Extends the lagged command up to until_s: df/dt = (f_cmd - f) / tau, exact for a held command.
void PlantIdentifier::extendLag(double until_s) {
  if (commands_.empty()) return;
  for (std::size_t l = 0; l < lags_.size(); ++l) {
    auto& lagged = lagged_[l];
    if (lagged.empty()) lagged.emplace_back(commands_.front().first, commands_.front().second);
    const double decay = lags_[l] > 0.0 ? std::exp(-kLagGrid_s / lags_[l]) : 0.0;
    while (lagged.back().first + kLagGrid_s <= until_s) {
      const auto [t, f] = lagged.back();
      const Eigen::Vector2d target = commandAt(t);
      lagged.emplace_back(t + kLagGrid_s, target + (f - target) * decay);
    }
  }
}

void PlantIdentifier::resetData() {
  commands_.clear();
  for (auto& lagged : lagged_) lagged.clear();
  info_.clear();
  for (CommandFilter& cf : command_filters_) cf = CommandFilter();
  filter_has_yaw_ = false;
  filter_yaw_rate_radps_ = 0.0;
  have_window_start_ = false;
  last_command_s_ = last_velocity_s_ = -1e300;
}

Eigen::Vector2d PlantIdentifier::meanCommand_W(std::size_t lag, double delay_s, const Window& w) const {
  if (filteringCommands()) {
    // Already in the world frame, at the velocity's sample stamps: the mean over [t0 - delay, t1 - delay]
    // of the samples joined by straight lines, as the velocity's mean is taken. The mean of the samples
    // falling in the window moved in steps of the sample period as the delay moved (8 ms at 120 Hz,
    // against the bank's 12.5 ms spacing, while c1 moves ~1 % per ms of delay). make sweep's goal-domain
    // runs, three seed sets: 3237 -> 3239 of 3240 within 10 % (session 11, measured).
    const auto& out = command_filters_[lag].out;
    const double a = w.t0 - delay_s, b = w.t1 - delay_s;
    if (out.empty() || !(b > a)) return Eigen::Vector2d::Zero();
    Eigen::Vector2d integral = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i + 1 < out.size(); ++i) {
      const double s0 = out[i].first, s1 = out[i + 1].first;
      if (s1 <= a || s1 <= s0) continue;
      if (s0 >= b) break;
      const double lo = std::max(a, s0), hi = std::min(b, s1);
      const auto at = [&](double t) {
        return Eigen::Vector2d(out[i].second + (out[i + 1].second - out[i].second) * ((t - s0) / (s1 - s0)));
      };
      integral += 0.5 * (hi - lo) * (at(lo) + at(hi));
    }
    // Before the first or after the last sample the command is held (update() waits for samples that
    // cover the longest delay, so this is at most a sample period).
    if (a < out.front().first) integral += (std::min(b, out.front().first) - a) * out.front().second;
    if (b > out.back().first) integral += (b - std::max(a, out.back().first)) * out.back().second;
    return integral / (b - a);
  }
  // Mean over the grid samples of the lagged body-frame command in [t0 - delay, t1 - delay], each turned
  // with the heading (linear between the window's samples) at the moment it acts, delay later.
  const auto& yaw = *w.yaw;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  std::size_t k = 0;
  for (const auto& [t, f] : lagged_[lag]) {
    const double acting_s = t + delay_s;
    if (acting_s < w.t0 - 1e-9) continue;
    if (acting_s > w.t1 + 1e-9) break;
    while (k + 2 < yaw.size() && yaw[k + 1].first <= acting_s) ++k;
    double psi = yaw[k].second;
    if (k + 1 < yaw.size()) {
      const double span = yaw[k + 1].first - yaw[k].first;
      const double a = span > 0.0 ? std::clamp((acting_s - yaw[k].first) / span, 0.0, 1.0) : 0.0;
      psi += a * (yaw[k + 1].second - yaw[k].second);
    }
    const double c = std::cos(psi), s = std::sin(psi);
    sum += Eigen::Vector2d(c * f.x() - s * f.y(), s * f.x() + c * f.y());
    ++n;
  }
  return n > 0 ? Eigen::Vector2d(sum / n) : Eigen::Vector2d::Zero();
}

void PlantIdentifier::addVelocity(double stamp_s, const Eigen::Vector2d& v_W, double yaw_rad) {
  requireFinite("PlantIdentifier velocity stamp", stamp_s);
  if (!v_W.allFinite()) throw std::invalid_argument("PlantIdentifier velocity_W must be finite");
  requireFinite("PlantIdentifier yaw_rad", yaw_rad);
  if (stamp_s < last_velocity_s_) {
    throw std::invalid_argument("PlantIdentifier velocity stamp went backwards");
  }
  last_velocity_s_ = stamp_s;
  if (filteringCommands()) filterCommands(stamp_s, yaw_rad);
  const Eigen::Vector2d heading(std::cos(yaw_rad), std::sin(yaw_rad));
  // Unwrapped against the previous sample, so that the heading interpolates across +-pi.
  const double yaw_unwrapped =
      window_yaw_.empty() ? yaw_rad : window_yaw_.back().second + std::remainder(yaw_rad - window_yaw_.back().second, 2.0 * M_PI);
  if (!have_window_start_) {
    window_yaw_.clear();
    have_window_start_ = true;
    window_start_s_ = stamp_s;
    window_start_v_ = v_W;
    window_v_integral_.setZero();
    window_heading_integral_.setZero();
  } else {
    const double dt = stamp_s - last_sample_s_;
    window_v_integral_ += 0.5 * dt * (last_sample_v_ + v_W);
    window_heading_integral_ += 0.5 * dt * (last_sample_heading_ + heading);
  }
  last_sample_s_ = stamp_s;
  last_sample_v_ = v_W;
  last_sample_heading_ = heading;
  window_yaw_.emplace_back(stamp_s, yaw_unwrapped);
  if (stamp_s - window_start_s_ < config_.window_s) return;
  const double h = stamp_s - window_start_s_;
  Window w{window_start_s_, stamp_s, window_start_v_, v_W, window_v_integral_ / h, window_heading_integral_ / h, &window_yaw_};
  update(w);
  // The next window starts with this sample.
  window_yaw_.erase(window_yaw_.begin(), window_yaw_.end() - 1);
  window_start_s_ = stamp_s;
  window_start_v_ = v_W;
  window_v_integral_.setZero();
  window_heading_integral_.setZero();
}

void PlantIdentifier::update(const Window& w) {
  const double t0 = w.t0, t1 = w.t1;
  const double h = t1 - t0;
  const double max_delay = *std::max_element(config_.delays_s.begin(), config_.delays_s.end());
  const double min_delay = *std::min_element(config_.delays_s.begin(), config_.delays_s.end());
  // Every candidate needs its commands: the oldest command must cover t0 - max delay.
  if (commands_.empty() || commands_.front().first > t0 - max_delay) return;
  for (const CommandFilter& cf : command_filters_) {  // the filtered commands must cover it too
    if (cf.out.empty() || cf.out.front().first > t0 - max_delay) return;
  }
  extendLag(t1 - min_delay);
  const Eigen::Vector2d y = (w.v1 - w.v0) / h;
  const Eigen::Vector2d& v_mean = w.v_mean;
  // The body-frame bias's regressor per world axis: rows of the mean rotation R(yaw) over the window.
  const double c = w.heading_mean.x(), s = w.heading_mean.y();
  const auto regressor = [&](const Eigen::Vector2d& f_mean_W, int axis) {
    return axis == 0 ? Eigen::Vector4d(f_mean_W.x(), -v_mean.x(), c, -s) : Eigen::Vector4d(f_mean_W.y(), -v_mean.y(), s, c);
  };

  // Excitation gate on the windowed information of the nominal-delay regressors (the same for all
  // candidates up to the delay shift), normalised by the window count and the regressor scales.
  const double d_ref = config_.delays_s[config_.delays_s.size() / 2];
  Eigen::Matrix4d info = Eigen::Matrix4d::Zero();
  const Eigen::Vector4d scale(1.0 / 0.1, 1.0 / 1.0, 1.0, 1.0);  // f ~ 0.1, v ~ 1 m/s
  const Eigen::Vector2d f_ref_W = meanCommand_W(0, d_ref, w);
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::Vector4d phi = regressor(f_ref_W, axis).cwiseProduct(scale);
    info += phi * phi.transpose();
  }
  info_.emplace_back(t1, info);
  while (!info_.empty() && info_.front().first < t1 - config_.info_window_s) info_.pop_front();
  Eigen::Matrix4d windowed = Eigen::Matrix4d::Zero();
  for (const auto& w : info_) windowed += w.second;
  windowed /= static_cast<double>(info_.size());
  const double excitation = smallestEigenvalue(windowed);
  const bool excited = excitation >= config_.min_excitation;
  estimate_.excitation = excitation;
  if (!excited) return;  // hover or steady cruise: the data does not say anything about all four
  excited_once_ = true;

  for (Candidate& c : bank_) {
    const Eigen::Vector2d f_W = meanCommand_W(c.lag, c.delay_s, w);
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector4d phi = regressor(f_W, axis);
      const double residual = y[axis] - phi.dot(c.theta);  // a priori
      const double lambda = axis == 0 ? config_.forgetting : 1.0;  // forget once per window
      const Eigen::Vector4d Pphi = c.P * phi;
      const double denom = lambda + phi.dot(Pphi);
      // The least-squares cost of this candidate's best fit to all its (forgotten) data, recursively:
      // J_n = lambda J_n-1 + lambda e^2 / (lambda + phi' P phi), e the a-priori residual.
      c.cost = lambda * c.cost + lambda * residual * residual / denom;
      c.count = lambda * c.count + 1.0;
      const Eigen::Vector4d k = Pphi / denom;
      c.theta += k * residual;
      c.P = (c.P - k * Pphi.transpose()) / lambda;
      // Keep P symmetric and its trace bounded (constant-trace safeguard against windup).
      c.P = 0.5 * (c.P + c.P.transpose());
      const double trace = c.P.trace();
      if (trace > 4.0 * kInitialCovariance) c.P *= 4.0 * kInitialCovariance / trace;
    }
  }
  ++estimate_.updates;
  choose();
}

double PlantIdentifier::residualRms(const Candidate& c) {
  // Residual variance of a least-squares fit with 4 parameters to `count` (weighted) equations.
  return c.count > 4.0 ? std::sqrt(std::max(0.0, c.cost) / (c.count - 4.0)) : 0.0;
}

std::vector<PlantIdentifier::CandidateView> PlantIdentifier::candidates() const {
  std::vector<CandidateView> out;
  for (const Candidate& c : bank_) {
    const double c1 = c.theta[1];
    out.push_back({c.delay_s, lags_[c.lag], c1, c1 > 0.0 ? c.theta[0] / c1 : 0.0, residualRms(c), c.weight});
  }
  return out;
}

void PlantIdentifier::choose() {
  const Candidate* best = &bank_.front();
  for (const Candidate& c : bank_) {
    if (c.cost < best->cost) best = &c;
  }
  // Average the candidates by their likelihood (Gaussian residuals of the best fit's variance),
  // exp(-(J - J_min) / (2 sigma^2)), instead of taking the best one: c1 moves ~1 % per ms of delay,
  // and on a jittered link the best delay flips between neighbours (c1 -12 % or +2 % in two runs of
  // the same rostest, measured); the average moves smoothly between them.
  const double sigma2 = std::max(1e-12, residualRms(*best) * residualRms(*best));
  Eigen::Vector4d theta = Eigen::Vector4d::Zero();
  double weight_sum = 0.0, delay = 0.0, lag = 0.0;
  for (Candidate& c : bank_) {
    c.weight = std::exp(-std::max(0.0, c.cost - best->cost) / (2.0 * sigma2));
    theta += c.weight * c.theta;
    delay += c.weight * c.delay_s;
    lag += c.weight * lags_[c.lag];
    weight_sum += c.weight;
  }
  for (Candidate& c : bank_) c.weight /= weight_sum;
  theta /= weight_sum;
  const double theta1 = theta[0], theta2 = theta[1];
  estimate_.delay_s = delay / weight_sum;
  estimate_.tilt_time_constant_s = lag / weight_sum;
  estimate_.residual_rms_mps2 = residualRms(*best);
  estimate_.bias_mps2_B = theta.tail<2>();
  const double cy = last_sample_heading_.x(), sy = last_sample_heading_.y();
  estimate_.bias_mps2_W = Eigen::Vector2d(cy * estimate_.bias_mps2_B.x() - sy * estimate_.bias_mps2_B.y(),
                                          sy * estimate_.bias_mps2_B.x() + cy * estimate_.bias_mps2_B.y());
  const double c1 = theta2, c2 = theta2 > 0.0 ? theta1 / theta2 : 0.0;
  const auto inside = [&](double value, double nominal) {
    return value >= config_.bound_low * nominal && value <= config_.bound_high * nominal;
  };
  // Uncertainty of theta1 = c1 c2 and theta2 = c1 (RLS: cov ~ sigma^2 P); c2 = theta1 / theta2 adds both.
  const double var = residualRms(*best) * residualRms(*best);
  const double rel1 = theta1 > 0.0 ? std::sqrt(std::max(0.0, var * best->P(0, 0))) / theta1 : 1.0;
  const double rel2 = theta2 > 0.0 ? std::sqrt(std::max(0.0, var * best->P(1, 1))) / theta2 : 1.0;
  estimate_.relative_sd = std::isfinite(rel1 + rel2) ? std::max(rel2, std::hypot(rel1, rel2)) : 1.0;
  estimate_.confidence = estimate_.updates >= static_cast<std::size_t>(config_.min_updates)
                             ? std::clamp(1.0 - estimate_.relative_sd / 0.2, 0.0, 1.0)
                             : 0.0;
  const bool in_bounds = inside(c1, config_.nominal_drag_per_s) && inside(c2, config_.nominal_thrust_speed_mps);
  estimate_.valid = excited_once_ && in_bounds && std::isfinite(c1) && std::isfinite(c2);
  if (estimate_.valid) {
    estimate_.drag_per_s = c1;
    estimate_.thrust_speed_mps = c2;
  } else {  // a bad estimate never reaches the mapping: the nominal model stays
    estimate_.confidence = 0.0;
    estimate_.drag_per_s = config_.nominal_drag_per_s;
    estimate_.thrust_speed_mps = config_.nominal_thrust_speed_mps;
  }
}

Eigen::Vector2d commandedThrustTilt_B(double linear_x, double linear_y, double euler_angle_max_rad) {
  const double pitch = std::clamp(linear_x, -1.0, 1.0) * euler_angle_max_rad;
  const double roll = -std::clamp(linear_y, -1.0, 1.0) * euler_angle_max_rad;
  return Eigen::Vector2d(std::cos(roll) * std::sin(pitch), -std::sin(roll));
}

Eigen::Vector2d commandedThrustTilt_W(double linear_x, double linear_y, double yaw_rad, double euler_angle_max_rad) {
  const Eigen::Vector2d f_B = commandedThrustTilt_B(linear_x, linear_y, euler_angle_max_rad);
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return Eigen::Vector2d(c * f_B.x() - s * f_B.y(), s * f_B.x() + c * f_B.y());
}

}  // namespace pf_tracker
