#include "pf_tracker/core/sim/link_impairments.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <stdexcept>

namespace pf_tracker {

JitterDistribution parseJitterDistribution(const std::string& text, const std::string& field) {
  if (text == "uniform") return JitterDistribution::kUniform;
  if (text == "normal") return JitterDistribution::kNormal;
  if (text == "exponential") return JitterDistribution::kExponential;
  throw std::invalid_argument(field + " must be uniform, normal or exponential, got '" + text + "'");
}

const char* toString(JitterDistribution d) {
  switch (d) {
    case JitterDistribution::kUniform: return "uniform";
    case JitterDistribution::kNormal: return "normal";
    case JitterDistribution::kExponential: return "exponential";
  }
  return "?";
}

bool LinkImpairmentConfig::any() const {
  return latency_jitter_s > 0.0 || at_loss_rate > 0.0 || navdata_loss_rate > 0.0 || navdata_velocity_noise_mps > 0.0 ||
         navdata_altitude_noise_m > 0.0 || navdata_attitude_noise_rad > 0.0;
}

void LinkImpairmentConfig::validate() const {
  requireInRange("latency_jitter_s", latency_jitter_s, 0.0, 1.0);
  // Below 1: a link that loses everything is not a link (the watchdog tests cover silence).
  requireInRange("at_loss_rate", at_loss_rate, 0.0, 0.99);
  requireInRange("navdata_loss_rate", navdata_loss_rate, 0.0, 0.99);
  requireInRange("navdata_velocity_noise_mps", navdata_velocity_noise_mps, 0.0, 5.0);
  requireInRange("navdata_altitude_noise_m", navdata_altitude_noise_m, 0.0, 5.0);
  requireInRange("navdata_attitude_noise_rad", navdata_attitude_noise_rad, 0.0, 1.0);
}

LinkImpairments::LinkImpairments(const LinkImpairmentConfig& config) : config_(config), rng_(config.seed) {
  config_.validate();
}

double LinkImpairments::commandDelay(double base_latency_s) {
  const double j = config_.latency_jitter_s;
  if (j <= 0.0) return base_latency_s;
  double extra = 0.0;
  switch (config_.jitter_distribution) {
    case JitterDistribution::kUniform: extra = std::uniform_real_distribution<double>(-j, j)(rng_); break;
    case JitterDistribution::kNormal: extra = std::normal_distribution<double>(0.0, j)(rng_); break;
    case JitterDistribution::kExponential: extra = std::exponential_distribution<double>(1.0 / j)(rng_); break;
  }
  return std::max(0.0, base_latency_s + extra);
}

bool LinkImpairments::dropAt() {
  return config_.at_loss_rate > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < config_.at_loss_rate;
}

bool LinkImpairments::dropNavdata() {
  return config_.navdata_loss_rate > 0.0 &&
         std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < config_.navdata_loss_rate;
}

double LinkImpairments::gaussian(double sigma) {
  return sigma > 0.0 ? std::normal_distribution<double>(0.0, sigma)(rng_) : 0.0;
}
double LinkImpairments::velocityNoise() { return gaussian(config_.navdata_velocity_noise_mps); }
double LinkImpairments::altitudeNoise() { return gaussian(config_.navdata_altitude_noise_m); }
double LinkImpairments::attitudeNoise() { return gaussian(config_.navdata_attitude_noise_rad); }

}  // namespace pf_tracker
