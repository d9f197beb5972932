#include "pf_tracker/core/ident/identification_maneuver.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <cmath>

namespace pf_tracker {
void IdentificationManeuverConfig::validate() const {
  requireInRange("IdentificationManeuverConfig.amplitude_m", amplitude_m, 1e-3, 2.0);
  requirePositive("IdentificationManeuverConfig.period_s", period_s);
  if (periods_per_axis < 1) throw std::invalid_argument("IdentificationManeuverConfig.periods_per_axis must be >= 1");
  requireFinite("IdentificationManeuverConfig.max_duration_s", max_duration_s);
  if (max_duration_s < period_s) {
    throw std::invalid_argument("IdentificationManeuverConfig.max_duration_s must be at least period_s");
  }
  requireInRange("IdentificationManeuverConfig.min_confidence", min_confidence, 0.0, 1.0);
}

IdentificationManeuver::IdentificationManeuver(const IdentificationManeuverConfig& config) : config_(config) {
  config_.validate();
}

void IdentificationManeuver::start(double now_s) {
  started_ = true;
  done_ = false;
  identified_ = false;
  start_s_ = now_s;
}

IdentificationManeuver::Reference IdentificationManeuver::reference(double now_s) const {
  Reference r;
  if (!running() || now_s < start_s_) return r;
  const double P = config_.period_s, A = config_.amplitude_m;
  const double elapsed = now_s - start_s_;
  const long period = static_cast<long>(std::floor(elapsed / P));
  const int axis = (period / config_.periods_per_axis) % 2;  // 0: x, 1: y
  // Triangle wave through 0 at the start of each period: up to +A at P/4, down to -A at 3P/4, back.
  const double phase = elapsed / P - static_cast<double>(period);
  double x, v;
  const double speed = 4.0 * A / P;
  if (phase < 0.25) {
    x = 4.0 * A * phase;
    v = speed;
  } else if (phase < 0.75) {
    x = A - 4.0 * A * (phase - 0.25);
    v = -speed;
  } else {
    x = -A + 4.0 * A * (phase - 0.75);
    v = speed;
  }
  r.offset_W[axis] = x;
  r.velocity_W[axis] = v;
  return r;
}

bool IdentificationManeuver::update(double now_s, const PlantEstimate& estimate) {
  if (!running()) return done_;
  const double elapsed = now_s - start_s_;
  if (estimate.valid && estimate.confidence >= config_.min_confidence) {
    identified_ = true;
    done_ = true;
  } else if (elapsed >= config_.max_duration_s) {
    done_ = true;
  }
  return done_;
}

}  // namespace pf_tracker
