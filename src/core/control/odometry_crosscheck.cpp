#include "pf_tracker/core/control/odometry_crosscheck.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <cmath>
#include <cstdio>

namespace pf_tracker {

void OdometryCrosscheckConfig::validate() const {
  requirePositive("window_s", window_s);
  requirePositive("tolerance_m", tolerance_m);
  requireInRange("speed_fraction", speed_fraction, 0.0, 2.0);
  requireInRange("timing_uncertainty_s", timing_uncertainty_s, 0.0, 1.0);
  requireInRange("confirm_samples", confirm_samples, 1, 1000);
  requirePositive("navdata_max_gap_s", navdata_max_gap_s);
}

namespace {
const OdometryCrosscheckConfig& validated(const OdometryCrosscheckConfig& c) {
  c.validate();
  return c;
}
}  // namespace

OdometryCrosscheck::OdometryCrosscheck(const OdometryCrosscheckConfig& config) : config_(validated(config)) {}

void OdometryCrosscheck::reset() {
  navdata_.clear();
  own_.clear();
  have_yaw_ = false;
  beyond_count_ = 0;
  tripped_ = false;
  reason_.clear();
  max_disagreement_m_ = 0.0;
}

void OdometryCrosscheck::addNavdataVelocity(double stamp_s, const Eigen::Vector2d& velocity_B) {
  if (!config_.enabled || !have_yaw_ || !std::isfinite(stamp_s) || !velocity_B.allFinite()) return;
  if (!navdata_.empty() && stamp_s <= navdata_.back().stamp_s) return;  // out of order: keep the history sorted
  // Body -> world with the mocap yaw of the moment (a navdata heading has an unknown offset).
  const double c = std::cos(last_yaw_rad_), s = std::sin(last_yaw_rad_);
  navdata_.push_back({stamp_s, Eigen::Vector2d(c * velocity_B.x() - s * velocity_B.y(),
                                               s * velocity_B.x() + c * velocity_B.y())});
  const double keep_from = stamp_s - config_.window_s - 2.0 * config_.navdata_max_gap_s;
  while (navdata_.size() > 2 && navdata_[1].stamp_s < keep_from) navdata_.pop_front();
}

bool OdometryCrosscheck::integrate(double t0, double t1, Eigen::Vector2d* displacement_W,
                                   Eigen::Vector2d* velocity_change_W) const {
  // Zero-order hold: sample i's velocity holds from its stamp to the next one's.
  std::size_t i = 0;
  while (i + 1 < navdata_.size() && navdata_[i + 1].stamp_s <= t0) ++i;
  if (navdata_.empty() || navdata_[i].stamp_s > t0 || t0 - navdata_[i].stamp_s > config_.navdata_max_gap_s) {
    return false;
  }
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  const Eigen::Vector2d v_start = navdata_[i].velocity_W;
  Eigen::Vector2d v_end = v_start;
  double t = t0;
  for (; i < navdata_.size() && t < t1; ++i) {
    const double next = i + 1 < navdata_.size() ? std::min(navdata_[i + 1].stamp_s, t1) : t1;
    if (next - navdata_[i].stamp_s > config_.navdata_max_gap_s && i + 1 < navdata_.size()) return false;
    if (i + 1 == navdata_.size() && t1 - navdata_[i].stamp_s > config_.navdata_max_gap_s) return false;
    d += navdata_[i].velocity_W * (next - t);
    v_end = navdata_[i].velocity_W;
    t = next;
  }
  *displacement_W = d;
  *velocity_change_W = v_end - v_start;
  return true;
}

bool OdometryCrosscheck::addOwnState(double stamp_s, const Eigen::Vector2d& position_W, double yaw_rad) {
  if (!config_.enabled) return true;
  if (!std::isfinite(stamp_s) || !position_W.allFinite() || !std::isfinite(yaw_rad)) return !tripped_;
  last_yaw_rad_ = yaw_rad;
  have_yaw_ = true;
  if (!own_.empty() && stamp_s <= own_.back().stamp_s) return !tripped_;
  own_.push_back({stamp_s, position_W});
  while (own_.size() > 1 && own_.front().stamp_s < stamp_s - config_.window_s) own_.pop_front();
  if (tripped_) return false;

  const OwnSample& first = own_.front();
  if (stamp_s - first.stamp_s < 0.5 * config_.window_s) return true;  // not enough history yet
  Eigen::Vector2d navdata_displacement, velocity_change;
  if (!integrate(first.stamp_s, stamp_s, &navdata_displacement, &velocity_change)) {
    beyond_count_ = 0;
    return true;  // no odometry to compare with: no verdict
  }
  const Eigen::Vector2d mocap_displacement = position_W - first.position_W;
  const double disagreement_m = (mocap_displacement - navdata_displacement).norm();
  max_disagreement_m_ = std::max(max_disagreement_m_, disagreement_m);
  const double allowed_m = config_.tolerance_m +
                           config_.speed_fraction * std::max(mocap_displacement.norm(), navdata_displacement.norm()) +
                           config_.timing_uncertainty_s * velocity_change.norm();
  if (disagreement_m <= allowed_m) {
    beyond_count_ = 0;
    return true;
  }
  if (++beyond_count_ < config_.confirm_samples) return true;
  tripped_ = true;
  char text[200];
  std::snprintf(text, sizeof text,
                "mocap disagrees with the drone's odometry: moved %.2f m in %.2f s, navdata velocity says %.2f m "
                "(%.2f m apart, allowed %.2f m)",
                mocap_displacement.norm(), stamp_s - first.stamp_s, navdata_displacement.norm(), disagreement_m,
                allowed_m);
  reason_ = text;
  return false;
}

}  // namespace pf_tracker
