#include "pf_tracker/core/safety/safety_filter.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kUnitTolerance = 1e-3;
constexpr double kMeasuredViolation_mps = 0.05;
constexpr double kMinStallSpeed_mps = 0.2;  // below this wish there is no deadlock to break
constexpr double kMinDecel_mps2 = 0.05;     // SafetyFilter::horizontalDecel's floor

/// Reaction time and deceleration along a unit direction u, blended by its vertical share: the
/// horizontal and vertical loops of the AR.Drone are separate, a slanted row needs both.
void directional(const SafetyConfig& c, double horizontal_decel_mps2, const Eigen::Vector3d& u, double age_s,
                 double* T, double* a) {
  const double z2 = std::min(1.0, u.z() * u.z());
  const double h2 = 1.0 - z2;
  *T = h2 * c.reaction_time_s + z2 * c.vertical_reaction_time_s + age_s;
  // Harmonic blend: the time to brake along u is the sum of the per-axis shares.
  *a = 1.0 / (h2 / horizontal_decel_mps2 + z2 / c.vertical_decel_mps2);
}

}  // namespace

const char* toString(SafetyStatus status) {
  switch (status) {
    case SafetyStatus::Disabled: return "disabled";
    case SafetyStatus::Ok: return "ok";
    case SafetyStatus::Active: return "active";
    case SafetyStatus::Infeasible: return "infeasible";
  }
  return "unknown";
}

void SafetyConfig::validate() const {
  requireNonNegative("SafetyConfig.static_margin_m", static_margin_m);
  requireNonNegative("SafetyConfig.body_margin_m", body_margin_m);
  requirePositive("SafetyConfig.peer_horizontal_m", peer_horizontal_m);
  requirePositive("SafetyConfig.peer_vertical_m", peer_vertical_m);
  requireNonNegative("SafetyConfig.peer_margin_m", peer_margin_m);
  requireNonNegative("SafetyConfig.tracking_buffer_m", tracking_buffer_m);
  requirePositive("SafetyConfig.reaction_time_s", reaction_time_s);
  requirePositive("SafetyConfig.vertical_reaction_time_s", vertical_reaction_time_s);
  requirePositive("SafetyConfig.horizontal_decel_mps2", horizontal_decel_mps2);
  requirePositive("SafetyConfig.vertical_decel_mps2", vertical_decel_mps2);
  requireInRange("SafetyConfig.horizontal_decel_fraction", horizontal_decel_fraction, 0.0, 1.0);
  requirePositive("SafetyConfig.speed_limit_mps", speed_limit_mps);
  requirePositive("SafetyConfig.vertical_speed_limit_mps", vertical_speed_limit_mps);
  if (speed_polygon_sides < 4 || speed_polygon_sides > 64) {
    throw std::invalid_argument("SafetyConfig.speed_polygon_sides must be in [4, 64], got " +
                                std::to_string(speed_polygon_sides));
  }
  requireFinite("SafetyConfig.geofence_min_W", geofence_min_W);
  requireFinite("SafetyConfig.geofence_max_W", geofence_max_W);
  requireNonNegative("SafetyConfig.geofence_stop_margin_m", geofence_stop_margin_m);
  if (geofence_enabled) {
    for (int i = 0; i < 3; ++i) {
      if (!(geofence_max_W(i) - geofence_min_W(i) > 2.0 * geofence_stop_margin_m)) {
        std::ostringstream msg;
        msg << "SafetyConfig.geofence_max_W[" << i << "] (" << geofence_max_W(i)
            << ") must exceed geofence_min_W + 2 * geofence_stop_margin_m (" << geofence_min_W(i) << " + "
            << 2.0 * geofence_stop_margin_m << ")";
        throw std::invalid_argument(msg.str());
      }
    }
  }
  requireInRange("SafetyConfig.stall_fraction", stall_fraction, 0.0, 1.0);
  requireInRange("SafetyConfig.headon_cos", headon_cos, 0.0, 1.0);
  requireInRange("SafetyConfig.sidestep_fraction", sidestep_fraction, 0.0, 2.0);
  requirePositive("SafetyConfig.max_measurement_age_s", max_measurement_age_s);
  requireNonNegative("SafetyConfig.dodge_gain", dodge_gain);
  requireInRange("SafetyConfig.peer_priority_bias", peer_priority_bias, 0.0, 0.45);
  requirePositive("SafetyConfig.dodge_range_m", dodge_range_m);
}

double peerResponsibility(const std::string& own_name, const std::string& peer_name, double bias) {
  if (own_name == peer_name) return 0.5;
  return own_name < peer_name ? 0.5 - bias : 0.5 + bias;
}

double maxClosingSpeed(double barrier_m, double reaction_time_s, double decel_mps2) {
  if (!(reaction_time_s > 0.0) || !(decel_mps2 > 0.0) || !std::isfinite(barrier_m)) {
    std::ostringstream msg;
    msg << "maxClosingSpeed needs a finite barrier, T > 0 and a > 0, got " << barrier_m << ", " << reaction_time_s
        << ", " << decel_mps2;
    throw std::invalid_argument(msg.str());
  }
  const double T = reaction_time_s;
  if (barrier_m < 0.0) return barrier_m / T;  // k = 1/T: C1 at the margin, opens the gap
  // Root of c T + c^2 / (2a) = h written without cancellation (valid at T = 0 too).
  return 2.0 * barrier_m / (T + std::sqrt(T * T + 2.0 * barrier_m / decel_mps2));
}

SafetyFilter::SafetyFilter(const SafetyConfig& config) : config_(config) {
  config_.validate();
  const int n = config_.speed_polygon_sides;
  for (int k = 0; k < n; ++k) {
    const double theta = 2.0 * kPi * k / n;
    SafetyRow r;
    r.id = "speed";
    r.hazard = false;
    r.row.normal = -Eigen::Vector3d(std::cos(theta), std::sin(theta), 0.0);
    r.row.offset = -config_.speed_limit_mps;
    r.row.tier = QpRow::Tier::Hard;
    fixed_rows_.push_back(r);
  }
  for (double sign : {1.0, -1.0}) {
    SafetyRow r;
    r.id = "speed";
    r.hazard = false;
    r.row.normal = Eigen::Vector3d(0.0, 0.0, -sign);
    r.row.offset = -config_.vertical_speed_limit_mps;
    r.row.tier = QpRow::Tier::Hard;
    fixed_rows_.push_back(r);
  }
}

void SafetyAirframe::validate() const {
  requireFinite("SafetyAirframe.drag_per_s", drag_per_s);
  requirePositive("SafetyAirframe.drag_per_s", drag_per_s);
  requireFinite("SafetyAirframe.full_tilt_speed_mps", full_tilt_speed_mps);
  requirePositive("SafetyAirframe.full_tilt_speed_mps", full_tilt_speed_mps);
}

double SafetyFilter::horizontalDecel(const SafetyAirframe& airframe, double approach_mps) const {
  if (config_.horizontal_decel_fraction <= 0.0) return config_.horizontal_decel_mps2;
  // Faster than the drone can flee: beyond the guarantee. The configured braking keeps the row
  // feasible far away, so the dodge can take the drone off the hazard's path (planned with what full
  // tilt has left, the 3 m/s bodies came to 0.29-0.47 m of the hull instead of 0.68-0.75 m).
  if (approach_mps >= std::min(config_.speed_limit_mps, airframe.full_tilt_speed_mps)) return config_.horizontal_decel_mps2;
  // Escaping ends at the hazard's speed along the normal; drag takes the most there.
  const double speed_left = airframe.full_tilt_speed_mps - std::max(0.0, approach_mps);
  const double available = config_.horizontal_decel_fraction * airframe.drag_per_s * speed_left;
  return std::max(kMinDecel_mps2, std::min(config_.horizontal_decel_mps2, available));
}

std::vector<SafetyRow> SafetyFilter::rows(const Eigen::Vector3d& position_W,
                                          const std::vector<SafetyHazard>& hazards) const {
  return rowsWith(position_W, hazards, nullptr);
}

std::vector<SafetyRow> SafetyFilter::rows(const Eigen::Vector3d& position_W, const std::vector<SafetyHazard>& hazards,
                                          const SafetyAirframe& airframe) const {
  airframe.validate();
  return rowsWith(position_W, hazards, &airframe);
}

std::vector<SafetyRow> SafetyFilter::rowsWith(const Eigen::Vector3d& position_W,
                                              const std::vector<SafetyHazard>& hazards,
                                              const SafetyAirframe* airframe) const {
  // The deceleration a row plans with, for a hazard coming at the drone at approach (<= 0: not coming).
  auto decelFor = [&](double approach_mps) {
    return airframe ? horizontalDecel(*airframe, approach_mps) : config_.horizontal_decel_mps2;
  };
  const double map_decel = decelFor(0.0);
  requireFinite("position_W", position_W);
  std::vector<SafetyRow> out;
  out.reserve(hazards.size() + 6 + fixed_rows_.size());
  const SafetyConfig& c = config_;
  for (std::size_t i = 0; i < hazards.size(); ++i) {
    const SafetyHazard& h = hazards[i];
    // The field names are built only when a check fails: this runs every control step.
    auto name = [&]() { return "hazards[" + std::to_string(i) + "] (" + h.id + ")"; };
    if (!h.velocity_W.allFinite()) requireFinite(name() + ".velocity_W", h.velocity_W);
    if (!(h.age_s >= 0.0 && h.age_s <= c.max_measurement_age_s)) {
      requireInRange(name() + ".age_s", h.age_s, 0.0, c.max_measurement_age_s);
    }
    SafetyRow r;
    r.id = h.id;
    r.kind = h.kind;
    double T = 0.0, a = 0.0;
    if (h.kind == SafetyHazard::Kind::Peer) {
      if (!h.peer_position_W.allFinite()) requireFinite(name() + ".peer_position_W", h.peer_position_W);
      // Scaled space S = diag(1, 1, s): the ellipsoid becomes a sphere of radius peer_horizontal_m.
      const double s = c.peer_horizontal_m / c.peer_vertical_m;
      Eigen::Vector3d Sdp = position_W - h.peer_position_W;
      Sdp.z() *= s;
      const double L = Sdp.norm();
      if (L < 1e-6) throw std::invalid_argument(name() + " is at the drone's own centre");
      Eigen::Vector3d w = Sdp / L;  // n' in scaled space
      w.z() *= s;                   // S n': d(d')/dt = (S n') . (v_i - v_j)
      const double w_norm = w.norm();
      const Eigen::Vector3d u = w / w_norm;
      // A cooperative peer brakes too (its share): the drone's own braking from its own speed.
      directional(c, decelFor(h.cooperative ? 0.0 : u.dot(h.velocity_W)), u, h.age_s, &T, &a);
      // Barrier in physical metres along u: the scaled gap divided by |S n'|.
      r.distance_m = (L - c.peer_horizontal_m - c.peer_margin_m - c.tracking_buffer_m) / w_norm;
      r.max_closing_mps = maxClosingSpeed(r.distance_m, T, a);
      r.row.normal = u;
      if (h.cooperative) {
        if (!(h.responsibility >= 0.01 && h.responsibility <= 0.99)) {
          requireInRange(name() + ".responsibility", h.responsibility, 0.01, 0.99);
        }
        r.row.offset = -h.responsibility * r.max_closing_mps;  // own share of the pair's budget, own velocity only
      } else {
        r.row.offset = u.dot(h.velocity_W) - r.max_closing_mps;
      }
      r.row.tier = h.cooperative ? QpRow::Tier::Soft : QpRow::Tier::Body;
    } else {
      if (!std::isfinite(h.clearance_m)) requireFinite(name() + ".clearance_m", h.clearance_m);
      if (!h.normal_W.allFinite()) requireFinite(name() + ".normal_W", h.normal_W);
      const double norm = h.normal_W.norm();
      if (std::abs(norm - 1.0) > kUnitTolerance) {
        std::ostringstream msg;
        msg << name() << ".normal_W must be a unit vector, got norm " << norm;
        throw std::invalid_argument(msg.str());
      }
      const Eigen::Vector3d n = h.normal_W / norm;
      directional(c, decelFor(n.dot(h.velocity_W)), n, h.age_s, &T, &a);
      const double margin = h.kind == SafetyHazard::Kind::Static ? c.static_margin_m : c.body_margin_m;
      r.distance_m = h.clearance_m - margin - c.tracking_buffer_m;
      r.max_closing_mps = maxClosingSpeed(r.distance_m, T, a);
      r.row.normal = n;
      r.row.offset = n.dot(h.velocity_W) - r.max_closing_mps;
      r.row.tier = h.kind == SafetyHazard::Kind::Static ? QpRow::Tier::Firm : QpRow::Tier::Body;
    }
    out.push_back(r);
  }
  if (c.geofence_enabled) {
    static const char* kFace[3][2] = {{"geofence:-x", "geofence:+x"}, {"geofence:-y", "geofence:+y"},
                                      {"geofence:-z", "geofence:+z"}};
    for (int axis = 0; axis < 3; ++axis) {
      for (int side = 0; side < 2; ++side) {
        SafetyRow r;
        r.id = kFace[axis][side];
        r.hazard = false;
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        n(axis) = side == 0 ? 1.0 : -1.0;  // from the face into the box
        const double wall = side == 0 ? position_W(axis) - c.geofence_min_W(axis)
                                      : c.geofence_max_W(axis) - position_W(axis);
        double T = 0.0, a = 0.0;
        directional(c, map_decel, n, 0.0, &T, &a);
        r.distance_m = wall - c.geofence_stop_margin_m;
        r.max_closing_mps = maxClosingSpeed(r.distance_m, T, a);
        r.row.normal = n;
        r.row.offset = -r.max_closing_mps;
        r.row.tier = QpRow::Tier::Firm;
        out.push_back(r);
      }
    }
  }
  out.insert(out.end(), fixed_rows_.begin(), fixed_rows_.end());
  return out;
}

SafetyDecision SafetyFilter::filter(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                                    const Eigen::Vector3d& v_desired_W,
                                    const std::vector<SafetyHazard>& hazards) const {
  return filterWith(position_W, velocity_W, v_desired_W, hazards, nullptr);
}

SafetyDecision SafetyFilter::filter(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                                    const Eigen::Vector3d& v_desired_W, const std::vector<SafetyHazard>& hazards,
                                    const SafetyAirframe& airframe) const {
  airframe.validate();
  return filterWith(position_W, velocity_W, v_desired_W, hazards, &airframe);
}

SafetyDecision SafetyFilter::filterWith(const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                                        const Eigen::Vector3d& v_desired_W, const std::vector<SafetyHazard>& hazards,
                                        const SafetyAirframe* airframe) const {
  requireFinite("velocity_W", velocity_W);
  requireFinite("v_desired_W", v_desired_W);
  SafetyDecision d;
  d.v_desired_W = v_desired_W;
  d.v_safe_W = v_desired_W;
  d.horizontal_decel_mps2 = airframe ? horizontalDecel(*airframe, 0.0) : config_.horizontal_decel_mps2;
  if (!config_.enabled) {
    d.status = SafetyStatus::Disabled;
    return d;
  }
  d.rows = rowsWith(position_W, hazards, airframe);
  std::vector<QpRow> qp;
  qp.reserve(d.rows.size());
  d.min_distance_m = std::numeric_limits<double>::infinity();
  for (const SafetyRow& r : d.rows) {
    qp.push_back(r.row);
    if (r.hazard) {
      d.min_distance_m = std::min(d.min_distance_m, r.distance_m);
      if (r.row.normal.dot(velocity_W) < r.row.offset - kMeasuredViolation_mps) d.measured_violation = true;
    }
  }

  // Dodge bodies sideways (see SafetyConfig::dodge_gain).
  Eigen::Vector3d wish_W = v_desired_W;
  for (std::size_t i = 0; i < hazards.size() && config_.dodge_gain > 0.0; ++i) {
    const SafetyHazard& h = hazards[i];
    const SafetyRow& r = d.rows[i];
    const bool body = h.kind == SafetyHazard::Kind::Body || (h.kind == SafetyHazard::Kind::Peer && !h.cooperative);
    if (!body || r.distance_m > config_.dodge_range_m) continue;
    const Eigen::Vector2d n_h = r.row.normal.head<2>();
    const Eigen::Vector2d v_o = h.velocity_W.head<2>();
    const double approach = n_h.dot(v_o);  // > 0: the body moves toward the drone
    const double speed = v_o.norm();
    if (approach <= 0.0 || speed < 1e-6) continue;
    const Eigen::Vector2d along = v_o / speed;
    Eigen::Vector2d off = n_h - n_h.dot(along) * along;  // from the body's path toward the drone
    if (off.norm() < 0.1) off = Eigen::Vector2d(along.y(), -along.x());  // on the path: its right
    const double weight = std::min(1.0, std::max(0.0, 1.0 - r.distance_m / config_.dodge_range_m));
    wish_W.head<2>() += config_.dodge_gain * approach * weight * off.normalized();
    d.dodge = true;
  }

  QpResult res = solveRelaxed(wish_W, qp);
  auto worst = [&](const QpResult& q) {
    int best = -1;
    double best_mult = -1.0;
    for (int j = 0; j < q.active_count; ++j) {
      if (q.multiplier[j] > best_mult) {
        best_mult = q.multiplier[j];
        best = q.active[j];
      }
    }
    return best;
  };
  int w = worst(res);

  // Deadlock tie-break: stalled on a row that the wish points straight into -> sidestep right. Only
  // against another drone or a body: the way around the map is the navigation function's (it plans
  // with hysteresis and knows which side is open), and a wish straight into a wall is, in a corridor,
  // the field's push from the opposite wall: sidestepping it ran the drone along the corridor at
  // 1.5 m/s, into a runner (full-stack corridor_runner_2mps).
  const double wish = v_desired_W.head<2>().norm();
  const bool moving_hazard = w >= 0 && d.rows[w].hazard && d.rows[w].kind != SafetyHazard::Kind::Static;
  if (moving_hazard && wish > kMinStallSpeed_mps && res.v.head<2>().norm() < config_.stall_fraction * wish) {
    Eigen::Vector2d n_h = d.rows[w].row.normal.head<2>();
    if (n_h.norm() > 1e-6) {
      n_h.normalize();
      const Eigen::Vector2d toward = -n_h;  // from the drone into the hazard
      if (toward.dot(v_desired_W.head<2>() / wish) > config_.headon_cos) {
        const Eigen::Vector2d right(toward.y(), -toward.x());
        Eigen::Vector3d biased = wish_W;
        biased.head<2>() += config_.sidestep_fraction * wish * right;
        res = solveRelaxed(biased, qp);
        w = worst(res);
        d.sidestep = true;
      }
    }
  }

  d.v_safe_W = res.v;
  d.worst_row = w;
  if (w >= 0) {
    d.worst_id = d.rows[w].id;
    d.worst_distance_m = d.rows[w].distance_m;
  }
  if (res.status == QpStatus::Relaxed || res.status == QpStatus::Infeasible) {
    d.status = SafetyStatus::Infeasible;
    d.relaxation_mps = res.relaxation;
    if (res.status == QpStatus::Infeasible) d.v_safe_W = Eigen::Vector3d::Zero();  // Hard rows contradict: stop
  } else {
    d.status = (res.v - v_desired_W).norm() > 1e-9 ? SafetyStatus::Active : SafetyStatus::Ok;
  }
  return d;
}

}  // namespace pf_tracker
