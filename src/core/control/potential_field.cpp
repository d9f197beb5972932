// The paper's potential field (sections 3-4), as corrected in DESIGN.md section 4.
//
// Corrections, each at the place it applies below:
//  (C1) eq. 2/3: the goal is not the target but the standoff point q_g = q_t + r_s u (the paper flies
//       to 1 m from the target), and the attraction is the descent of U = 1/2 lambda1 |q_g - q_d|^2.
//       Because u itself depends on q_d, U is written as a function of |e| = | |q_d - q_t|_h - r_s |
//       (and the altitude error); its exact gradient is then still lambda1 * e.
//  (C2) eq. 7 prints "+ lambda2 (p_d - p_t)": descending U = 1/2 lambda2 |p_d - p_t|^2 over p_d gives
//       lambda2 (p_t - p_d). The printed sign would be positive feedback on velocity error.
//  (C3) eq. 5 divides by a vector, (q_o - q_d)^3. Descending U = 1/2 eta1 / d^2 gives eta1 / d^3 along
//       the unit normal n (obstacle -> drone). d is the hull clearance minus a safety margin, so the
//       repulsion becomes infinite at the margin, not at the surface. It acts only for d < d0, where
//       the potential is shifted by -1/2 eta1 / d0^2 so that it is zero at d0 (same gradient).
//  (C4) eq. 8-9: the velocity repulsion must act only while closing in, along n, with the closing
//       speed c = max(0, -(p_d - p_o).n): U = 1/2 eta2 c^2, descent over p_d = eta2 c n. The print
//       (-eta2 (p_o - p_d), full vector, case split on a vector inequality) would also push the drone
//       sideways and along its motion.
//  (C5) eq. 10 sums without a bound; the AR.Drone's tilt limits a real speed, so the sum is saturated
//       to speed_limit keeping its direction (frames.hpp saturate()).
//  (C6) Far from the goal lambda1 * e would ask for a speed the drone cannot brake from in time; the
//       attraction follows phi(|e|) = min(lambda1 |e|, sqrt(2 a |e|), v_max) instead, the descent of
//       U = integral of phi (still a potential; equal to the paper's near the goal).
//  (C7) The collinear local minimum (drone, obstacle, target on one line: repulsion cancels
//       attraction) is escaped by a tangential term, turning left unless the geometry says otherwise.
#include "pf_tracker/core/control/potential_field.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kUnitTolerance = 1e-3;     // |normal| may differ from 1 by this (float64 messages)
constexpr double kOverTargetRadius_m = 1e-3;  // drone this close (horizontally) above the target
constexpr double kTinyDistance_m = 1e-9;

void requireDrone(const DroneState& drone) {
  requireFinite("drone.position_W", drone.position_W);
  requireFinite("drone.velocity_W", drone.velocity_W);
  requireFinite("drone.yaw_rad", drone.yaw_rad);
}

ObstacleSample checkedObstacle(const ObstacleSample& o, std::size_t index) {
  // The field names are built only when a check fails: this runs for every obstacle every step.
  auto name = [&]() { return "obstacles[" + std::to_string(index) + "]"; };
  if (!std::isfinite(o.clearance_m)) requireFinite(name() + ".clearance_m", o.clearance_m);
  if (!o.normal_W.allFinite()) requireFinite(name() + ".normal_W", o.normal_W);
  if (!o.nearest_point_W.allFinite()) requireFinite(name() + ".nearest_point_W", o.nearest_point_W);
  if (!o.velocity_W.allFinite()) requireFinite(name() + ".velocity_W", o.velocity_W);
  const double norm = o.normal_W.norm();
  if (std::abs(norm - 1.0) > kUnitTolerance) {
    std::ostringstream msg;
    msg << name() << ".normal_W must be a unit vector, got norm " << norm;
    throw std::invalid_argument(msg.str());
  }
  ObstacleSample out = o;
  out.normal_W /= norm;
  return out;
}

}  // namespace

PotentialField::PotentialField(const FieldConfig& config) : config_(config) { config_.validate(); }

// ---- attraction ----

Eigen::Vector3d PotentialField::standoffGoal(const Eigen::Vector3d& drone_position_W, double drone_yaw_rad,
                                             const Eigen::Vector3d& target_position_W) const {
  Eigen::Vector2d u = (drone_position_W - target_position_W).head<2>();
  const double rho = u.norm();
  if (rho < kOverTargetRadius_m) {
    // Straight above the target the direction is undefined: put the goal behind the drone's heading,
    // where it keeps facing the target (deterministic, continuous in yaw).
    u = -Eigen::Vector2d(std::cos(drone_yaw_rad), std::sin(drone_yaw_rad));
  } else {
    u /= rho;
  }
  Eigen::Vector3d goal;
  goal.head<2>() = target_position_W.head<2>() + config_.standoff_radius_m * u;
  goal.z() = config_.tracking_altitude_m;
  return goal;
}

void PotentialField::setAuthority(double ratio) {
  requirePositive("authority ratio", ratio);
  authority_ = ratio;
}

void PotentialField::setLoopDelay(double delay_s) {
  requireNonNegative("loop delay", delay_s);
  loop_delay_s_ = delay_s;
}

double PotentialField::lambda1() const {
  const double full = config_.lambda1_per_s;
  const double lagged = std::min(full, config_.lambda1_lagged_per_s);
  const double w = std::clamp((loop_delay_s_ - config_.lambda1_full_until_s) /
                                  (config_.lambda1_lagged_from_s - config_.lambda1_full_until_s),
                              0.0, 1.0);
  return full + (lagged - full) * w;
}

double PotentialField::approachAccel() const {
  const double a = config_.approach_accel_mps2;
  return config_.approach_scales_with_authority ? a * std::min(1.0, authority_) : a;
}

double PotentialField::attractivePotential(double goal_distance_m) const {
  requireNonNegative("goal_distance_m", goal_distance_m);
  const double s = goal_distance_m;
  const double l1 = lambda1();
  const double vmax = config_.speed_limit_mps;
  const double a = approachAccel();
  // Break points of phi(s) = min(l1 s, sqrt(2 a s), vmax).
  if (a > 0.0) {
    const double s1 = 2.0 * a / (l1 * l1);   // l1 s == sqrt(2 a s)
    const double s2 = vmax * vmax / (2.0 * a);  // sqrt(2 a s) == vmax
    if (s1 < s2) {
      const double k = std::sqrt(2.0 * a) * 2.0 / 3.0;  // integral of sqrt(2 a s) = k s^1.5
      const double u1 = 0.5 * l1 * s1 * s1;
      if (s <= s1) return 0.5 * l1 * s * s;
      const double u2 = u1 + k * (std::pow(s2, 1.5) - std::pow(s1, 1.5));
      if (s <= s2) return u1 + k * (std::pow(s, 1.5) - std::pow(s1, 1.5));
      return u2 + vmax * (s - s2);
    }
  }
  const double s3 = vmax / l1;  // l1 s == vmax
  if (s <= s3) return 0.5 * l1 * s * s;
  return 0.5 * l1 * s3 * s3 + vmax * (s - s3);
}

Eigen::Vector3d PotentialField::attractivePositionVelocity(const Eigen::Vector3d& error_W) const {
  const double s = error_W.norm();
  if (s < kTinyDistance_m) return Eigen::Vector3d::Zero();
  double speed = std::min(lambda1() * s, config_.speed_limit_mps);
  const double a = approachAccel();
  if (a > 0.0) speed = std::min(speed, std::sqrt(2.0 * a * s));
  return speed / s * error_W;
}

double PotentialField::attractiveVelocityPotential(const Eigen::Vector3d& drone_velocity_W,
                                                   const Eigen::Vector3d& target_velocity_W) const {
  return 0.5 * config_.lambda2 * (drone_velocity_W - target_velocity_W).squaredNorm();
}

Eigen::Vector3d PotentialField::attractiveVelocityVelocity(const Eigen::Vector3d& drone_velocity_W,
                                                           const Eigen::Vector3d& target_velocity_W) const {
  // (C2): the sign that descends the potential.
  return config_.lambda2 * (target_velocity_W - drone_velocity_W);
}

// ---- repulsion ----

double PotentialField::repulsionKnee_m() const {
  const double k_max = config_.repulsion_stiffness_max_per_s;
  if (k_max <= 0.0) return config_.min_clearance_m;
  // the paper's slope 3 eta1 / d^4 equals k_max here
  return std::max(config_.min_clearance_m, std::pow(3.0 * config_.eta1_m4ps / k_max, 0.25));
}

bool PotentialField::repulsionStiffnessCapped() const {
  return config_.repulsion_stiffness_max_per_s > 0.0 && repulsionKnee_m() > config_.min_clearance_m;
}

double PotentialField::repulsivePositionPotential(double clearance_m) const {
  const double d0 = config_.influence_distance_m;
  const double knee = std::min(repulsionKnee_m(), d0);
  const double eta1 = config_.eta1_m4ps;
  const double d = clearance_m - config_.safety_margin_m;
  if (d >= d0) return 0.0;
  const double shift = 0.5 * eta1 / (d0 * d0);  // (C3) zero at d0
  if (d >= knee) return 0.5 * eta1 / (d * d) - shift;
  const double at_knee = 0.5 * eta1 / (knee * knee) - shift;
  const double speed_at_knee = eta1 / (knee * knee * knee);
  // Inside the knee the potential goes on with the slope it had there (the clamp at min_clearance_m),
  // or with a slope growing at the stiffness limit: either way finite, C1 and still repulsive.
  const double depth = knee - d;
  if (!repulsionStiffnessCapped()) return at_knee + speed_at_knee * depth;
  return at_knee + speed_at_knee * depth + 0.5 * config_.repulsion_stiffness_max_per_s * depth * depth;
}

double PotentialField::repulsivePositionSpeed(double clearance_m) const {
  const double d = clearance_m - config_.safety_margin_m;
  if (d >= config_.influence_distance_m) return 0.0;
  const double knee = std::min(repulsionKnee_m(), config_.influence_distance_m);
  if (d >= knee) return config_.eta1_m4ps / (d * d * d);
  const double speed_at_knee = config_.eta1_m4ps / (knee * knee * knee);
  if (!repulsionStiffnessCapped()) return speed_at_knee;
  return speed_at_knee + config_.repulsion_stiffness_max_per_s * (knee - d);
}

double PotentialField::repulsiveVelocityPotential(const Eigen::Vector3d& relative_velocity_W,
                                                  const Eigen::Vector3d& normal_W) const {
  const double closing = std::max(0.0, -relative_velocity_W.dot(normal_W));
  return 0.5 * config_.eta2 * closing * closing;
}

Eigen::Vector3d PotentialField::repulsiveVelocityVelocity(const Eigen::Vector3d& relative_velocity_W,
                                                          const Eigen::Vector3d& normal_W) const {
  // (C4): along n only, and only while closing in.
  const double closing = std::max(0.0, -relative_velocity_W.dot(normal_W));
  return config_.eta2 * closing * normal_W;
}

int EscapeLatch::find(const std::string& id) const {
  for (const auto& e : side) {
    if (e.first == id) return e.second;
  }
  return 0;
}

void EscapeLatch::set(const std::string& id, int s) {
  for (auto& e : side) {
    if (e.first == id) {
      e.second = s;
      return;
    }
  }
  side.emplace_back(id, s);
}

void EscapeLatch::clearExcept(const std::vector<std::string>& keep_ids) {
  side.erase(std::remove_if(side.begin(), side.end(),
                            [&](const std::pair<std::string, int>& e) {
                              return std::find(keep_ids.begin(), keep_ids.end(), e.first) == keep_ids.end();
                            }),
             side.end());
}

RepulsiveTerm PotentialField::repulsion(const DroneState& drone, const ObstacleSample& obstacle,
                                        const Eigen::Vector3d& error_W, int latched_side,
                                        double escape_limit_mps) const {
  RepulsiveTerm term;
  term.id = obstacle.id;
  term.clearance_m = obstacle.clearance_m;
  const double d = obstacle.clearance_m - config_.safety_margin_m;
  term.field_distance_m = std::max(d, config_.min_clearance_m);
  term.active = d < config_.influence_distance_m;
  if (!term.active) return term;

  const Eigen::Vector3d& n = obstacle.normal_W;
  term.v_position_W = repulsivePositionSpeed(obstacle.clearance_m) * n;
  term.v_velocity_W = repulsiveVelocityVelocity(drone.velocity_W - obstacle.velocity_W, n);

  // (C7) Escape. Only an obstacle that blocks the way to the goal (its normal opposes the way, and it
  // is nearer than the goal) gets a tangential term; its size is escape_gain * blocking * |repulsion|,
  // so at the collinear equilibrium (repulsion == attraction) the drone slides sideways at
  // escape_gain times the attraction speed.
  const Eigen::Vector2d e_h = error_W.head<2>();
  const Eigen::Vector2d n_h = n.head<2>();
  const double e_norm = e_h.norm();
  const double n_norm = n_h.norm();
  if (config_.escape_gain <= 0.0 || e_norm < kTinyDistance_m || n_norm < kUnitTolerance) return term;
  const Eigen::Vector2d way = e_h / e_norm;
  const Eigen::Vector2d normal = n_h / n_norm;
  const double blocking = -normal.dot(way);
  if (blocking <= 0.0) return term;
  const double ahead = (obstacle.nearest_point_W - drone.position_W).head<2>().dot(way);
  if (ahead >= e_norm) return term;  // the obstacle is beyond the goal: it does not block
  // Tangent (z x n): of its two senses take the one leading toward the goal; when the way is within
  // collinear_tolerance of the normal (the local minimum) that choice is noise, so turn LEFT of the
  // way (z x way), deterministically. Once the drone has moved left the geometry keeps that side.
  Eigen::Vector2d tangent(-normal.y(), normal.x());
  const double along = tangent.dot(way);
  double side;
  if (latched_side != 0) {
    side = latched_side > 0 ? 1.0 : -1.0;  // chosen when this obstacle began to block: keep it
  } else if (std::abs(along) < config_.collinear_tolerance) {
    const Eigen::Vector2d left(-way.y(), way.x());
    side = tangent.dot(left) >= 0.0 ? 1.0 : -1.0;
  } else {
    side = along > 0.0 ? 1.0 : -1.0;
  }
  // Bounded by the attraction speed: the clamped repulsion can reach thousands of m/s near the margin,
  // and an escape of that size would fly the drone into the next obstacle.
  const double magnitude = std::min(escape_limit_mps,
      config_.escape_gain * blocking * (term.v_position_W + term.v_velocity_W).norm());
  term.v_escape_W.head<2>() = side * magnitude * tangent;
  // The side in the drone's terms: +1 when the tangent turns counter-clockwise around the obstacle.
  const Eigen::Vector2d sense = side * tangent;
  term.escape_side = (normal.x() * sense.y() - normal.y() * sense.x()) >= 0.0 ? 1 : -1;
  return term;
}

// ---- composition ----

FieldOutput PotentialField::compose(const DroneState& drone, const Eigen::Vector3d& goal_W,
                                    const Eigen::Vector3d& target_velocity_W, double yaw_reference_rad,
                                    const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch) const {
  FieldOutput out;
  out.goal_W = goal_W;
  out.error_W = goal_W - drone.position_W;
  out.v_attractive_position_W = attractivePositionVelocity(out.error_W);
  out.v_attractive_velocity_W = attractiveVelocityVelocity(drone.velocity_W, target_velocity_W);
  out.v_feedforward_W = target_velocity_W;  // paper eq. 3: move with the target
  out.v_attractive_W = out.v_attractive_position_W + out.v_attractive_velocity_W + out.v_feedforward_W;

  out.nearest_clearance_m = std::numeric_limits<double>::infinity();
  out.repulsive.reserve(obstacles.size());
  std::vector<std::string> blocking_ids;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleSample o = checkedObstacle(obstacles[i], i);
    out.nearest_clearance_m = std::min(out.nearest_clearance_m, o.clearance_m);
    // The latch stores the side as the turn around the obstacle (+1 counter-clockwise); repulsion()
    // takes it as the sign on its tangent z x n, which is the same convention.
    const int latched = latch ? latch->find(o.id) : 0;
    RepulsiveTerm term = repulsion(drone, o, out.error_W, latched, out.v_attractive_position_W.norm());
    if (latch) {
      if (term.escape_side != 0) {
        latch->set(o.id, term.escape_side);
        blocking_ids.push_back(o.id);
      }
    }
    out.v_repulsive_W += term.v_position_W + term.v_velocity_W;
    out.v_escape_W += term.v_escape_W;
    out.repulsive.push_back(std::move(term));
  }
  if (latch) latch->clearExcept(blocking_ids);  // an obstacle that stopped blocking forgets its side
  out.v_unsaturated_W = out.v_attractive_W + out.v_repulsive_W + out.v_escape_W;
  out.v_command_W = saturate(out.v_unsaturated_W, config_.speed_limit_mps);  // (C5)
  out.saturated = out.v_unsaturated_W.norm() > config_.speed_limit_mps;

  out.yaw_reference_rad = wrapAngle(yaw_reference_rad);
  out.yaw_error_rad = wrapAngle(out.yaw_reference_rad - drone.yaw_rad);
  out.yaw_rate_command_radps = saturate(config_.yaw_gain_per_s * out.yaw_error_rad, config_.yaw_rate_limit_radps);
  return out;
}

FieldOutput PotentialField::track(const DroneState& drone, const TargetState& target,
                                  const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch) const {
  requireDrone(drone);
  requireFinite("target.position_W", target.position_W);
  requireFinite("target.velocity_W", target.velocity_W);
  Eigen::Vector3d goal = standoffGoal(drone.position_W, drone.yaw_rad, target.position_W);
  if (!std::isnan(target.preferred_bearing_rad)) {
    requireFinite("target.preferred_bearing_rad", target.preferred_bearing_rad);
    // Restoring along the ring: turn the goal toward the preferred bearing by a fraction of the
    // error (bounded), faded out while the target walks.
    const Eigen::Vector2d u = goal.head<2>() - target.position_W.head<2>();
    const double speed = target.velocity_W.head<2>().norm();
    const double fade = std::clamp(1.0 - speed / config_.ring_restoring_fade_speed_mps, 0.0, 1.0);
    if (config_.ring_restoring_gain > 0.0 && fade > 0.0 && u.norm() > 1e-9) {
      const double bearing = std::atan2(u.y(), u.x());
      const double turn = std::clamp(config_.ring_restoring_gain * wrapAngle(target.preferred_bearing_rad - bearing),
                                     -config_.ring_restoring_max_rad, config_.ring_restoring_max_rad) * fade;
      const double r = u.norm();
      goal.x() = target.position_W.x() + r * std::cos(bearing + turn);
      goal.y() = target.position_W.y() + r * std::sin(bearing + turn);
    }
  }
  // The goal's height is fixed (tracking altitude): only the target's horizontal motion is followed.
  Eigen::Vector3d target_velocity = target.velocity_W;
  target_velocity.z() = 0.0;
  const Eigen::Vector2d to_target = (target.position_W - drone.position_W).head<2>();
  const double yaw_ref = to_target.norm() < kOverTargetRadius_m ? drone.yaw_rad
                                                                : std::atan2(to_target.y(), to_target.x());
  return compose(drone, goal, target_velocity, yaw_ref, obstacles, latch);
}

FieldOutput PotentialField::follow(const DroneState& drone, const Eigen::Vector3d& reference_position_W,
                                   const Eigen::Vector3d& reference_velocity_W, const Eigen::Vector3d& face_point_W,
                                   const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch) const {
  requireDrone(drone);
  requireFinite("slot position_W", reference_position_W);
  requireFinite("slot velocity_W", reference_velocity_W);
  requireFinite("face_point_W", face_point_W);
  Eigen::Vector3d reference_velocity = reference_velocity_W;
  reference_velocity.z() = 0.0;  // like track(): the height is held, only horizontal motion is followed
  const Eigen::Vector2d to_face = (face_point_W - drone.position_W).head<2>();
  const double yaw_ref = to_face.norm() < kOverTargetRadius_m ? drone.yaw_rad : std::atan2(to_face.y(), to_face.x());
  return compose(drone, reference_position_W, reference_velocity, yaw_ref, obstacles, latch);
}

FieldOutput PotentialField::hold(const DroneState& drone, const Eigen::Vector3d& hold_point_W, double hold_yaw_rad,
                                 const std::vector<ObstacleSample>& obstacles, EscapeLatch* latch) const {
  requireDrone(drone);
  requireFinite("hold_point_W", hold_point_W);
  requireFinite("hold_yaw_rad", hold_yaw_rad);
  return compose(drone, hold_point_W, Eigen::Vector3d::Zero(), hold_yaw_rad, obstacles, latch);
}

}  // namespace pf_tracker
