#include "pf_tracker/core/control/controller_geofence.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace pf_tracker {

void GeofenceConfig::validate() const {
  requireFinite("geofence.min", min_W);
  requireFinite("geofence.max", max_W);
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (!(min_W[i] < max_W[i])) {
      throw std::invalid_argument(std::string("geofence.min.") + kAxis[i] + " (" + std::to_string(min_W[i]) +
                                  ") must be < geofence.max." + kAxis[i] + " (" + std::to_string(max_W[i]) + ")");
    }
  }
  requireNonNegative("geofence.goal_margin_m", goal_margin_m);
  requireNonNegative("geofence.stop_margin_m", stop_margin_m);
  requirePositive("geofence.brake_gain_per_s", brake_gain_per_s);
  const double smallest = (max_W - min_W).minCoeff();
  if (2.0 * std::max(goal_margin_m, stop_margin_m) >= smallest) {
    throw std::invalid_argument("geofence margins (goal " + std::to_string(goal_margin_m) + " m, stop " +
                                std::to_string(stop_margin_m) + " m) leave no room in a box " +
                                std::to_string(smallest) + " m wide");
  }
}

Geofence::Geofence(const GeofenceConfig& config) : config_(config) { config_.validate(); }

bool Geofence::contains(const Eigen::Vector3d& p) const {
  return (p.array() >= config_.min_W.array()).all() && (p.array() <= config_.max_W.array()).all();
}

Eigen::Vector3d Geofence::clampGoal(const Eigen::Vector3d& goal_W) const {
  const Eigen::Vector3d lo = config_.min_W.array() + config_.goal_margin_m;
  const Eigen::Vector3d hi = config_.max_W.array() - config_.goal_margin_m;
  return goal_W.cwiseMax(lo).cwiseMin(hi);
}

Eigen::Vector3d Geofence::limitVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                                        bool* limited) const {
  Eigen::Vector3d out = v;
  for (int i = 0; i < 3; ++i) {
    // room left before the stop line of the wall the velocity points to
    if (out[i] > 0.0) {
      const double room = config_.max_W[i] - config_.stop_margin_m - p[i];
      const double cap = config_.brake_gain_per_s * room;  // negative beyond the stop line: push back
      out[i] = std::min(out[i], cap);
    } else if (out[i] < 0.0) {
      const double room = p[i] - (config_.min_W[i] + config_.stop_margin_m);
      const double cap = -config_.brake_gain_per_s * room;
      out[i] = std::max(out[i], cap);
    } else {
      // zero desired speed beyond a stop line still gets the push back
      const double over_hi = p[i] - (config_.max_W[i] - config_.stop_margin_m);
      const double over_lo = (config_.min_W[i] + config_.stop_margin_m) - p[i];
      if (over_hi > 0.0) out[i] = -config_.brake_gain_per_s * over_hi;
      if (over_lo > 0.0) out[i] = config_.brake_gain_per_s * over_lo;
    }
  }
  if (limited) *limited = !(out.array() == v.array()).all();
  return out;
}

double Geofence::wallDistance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d to_min = p - config_.min_W;
  const Eigen::Vector3d to_max = config_.max_W - p;
  return std::min(to_min.minCoeff(), to_max.minCoeff());
}

}  // namespace pf_tracker
