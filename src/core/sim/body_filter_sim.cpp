#include "pf_tracker/core/sim/body_filter_sim.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace pf_tracker {

void MocapSimConfig::validate() const {
  requireInRange("rate_hz", rate_hz, 1.0, 10000.0);
  requireInRange("latency_s", latency_s, 0.0, 1.0);
  requireNonNegative("position_noise_m", position_noise_m);
  requireNonNegative("orientation_noise_rad", orientation_noise_rad);
  requireNonNegative("occlusion_rate_hz", occlusion_rate_hz);
  requirePositive("occlusion_min_s", occlusion_min_s);
  if (!(occlusion_max_s >= occlusion_min_s)) {
    throw std::invalid_argument("occlusion_max_s must be >= occlusion_min_s");
  }
  for (std::size_t i = 0; i < scripted.size(); ++i) {
    requireNonNegative("occlusions[" + std::to_string(i) + "].start", scripted[i].start_s);
    requirePositive("occlusions[" + std::to_string(i) + "].duration", scripted[i].duration_s);
  }
}

bool PoseHistory::add(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Eigen::Vector3d& v) {
  if (!std::isfinite(t) || !p.allFinite() || !v.allFinite() || !q.coeffs().allFinite() || q.norm() < 0.5) {
    return false;
  }
  if (!samples_.empty() && t <= samples_.back().t) return false;
  samples_.push_back({t, p, v, q.normalized()});
  while (samples_.size() > 2 && samples_.front().t < t - keep_s_) samples_.pop_front();
  return true;
}

std::optional<std::pair<Eigen::Vector3d, Eigen::Quaterniond>> PoseHistory::at(double t) const {
  if (samples_.empty() || t < samples_.front().t) return std::nullopt;
  const Sample& last = samples_.back();
  if (t >= last.t) {
    if (t - last.t > max_extrapolation_s_) return std::nullopt;
    return std::make_pair(Eigen::Vector3d(last.p + last.v * (t - last.t)), last.q);
  }
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t, [](double v, const Sample& s) { return v < s.t; });
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  const double u = (t - a.t) / (b.t - a.t);
  return std::make_pair(Eigen::Vector3d((1.0 - u) * a.p + u * b.p), a.q.slerp(u, b.q));
}

MocapObserver::MocapObserver(const MocapSimConfig& config, const std::vector<std::string>& bodies)
    : config_(config), names_(bodies) {
  config_.validate();
  for (const auto& e : config_.scripted) {
    if (std::find(names_.begin(), names_.end(), e.body) == names_.end()) {
      throw std::invalid_argument("occlusion episode names unknown body '" + e.body + "'");
    }
  }
  noise_.resize(names_.size());
  for (std::size_t i = 0; i < names_.size(); ++i) {
    // One stream per body, so adding a body does not change the noise of the others.
    std::seed_seq seq{config_.seed, static_cast<std::uint32_t>(i)};
    noise_[i].rng.seed(seq);
    drawEpisode(noise_[i], 0.0);
  }
}

void MocapObserver::drawEpisode(BodyNoise& b, double from_s) {
  if (config_.occlusion_rate_hz <= 0.0) {
    b.next_start = b.next_end = std::numeric_limits<double>::infinity();
    return;
  }
  std::exponential_distribution<double> gap(config_.occlusion_rate_hz);
  std::uniform_real_distribution<double> len(config_.occlusion_min_s, config_.occlusion_max_s);
  b.next_start = from_s + gap(b.rng);
  b.next_end = b.next_start + len(b.rng);
}

bool MocapObserver::occluded(std::size_t body, double t) {
  for (const auto& e : config_.scripted) {
    if (e.body == names_.at(body) && t >= e.start_s && t < e.start_s + e.duration_s) return true;
  }
  BodyNoise& b = noise_.at(body);
  while (t >= b.next_end) drawEpisode(b, b.next_end);
  return t >= b.next_start;
}

std::optional<std::pair<Eigen::Vector3d, Eigen::Quaterniond>> MocapObserver::observe(std::size_t body, double t,
                                                                                      const Eigen::Vector3d& p,
                                                                                      const Eigen::Quaterniond& q) {
  if (occluded(body, t)) return std::nullopt;
  std::mt19937& rng = noise_[body].rng;
  std::normal_distribution<double> np(0.0, config_.position_noise_m), nq(0.0, config_.orientation_noise_rad);
  const Eigen::Vector3d dp(np(rng), np(rng), np(rng));
  const Eigen::Vector3d dr(nq(rng), nq(rng), nq(rng));
  Eigen::Quaterniond noisy = q;
  if (dr.norm() > 0.0) noisy = Eigen::Quaterniond(Eigen::AngleAxisd(dr.norm(), dr.normalized())) * q;
  return std::make_pair(Eigen::Vector3d(p + dp), noisy.normalized());
}

}  // namespace pf_tracker
