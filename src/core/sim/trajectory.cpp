#include "pf_tracker/core/sim/trajectory.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pf_tracker {
namespace {

// Walking person: how far ahead (beyond one turning diameter) the walker looks for the area boundary
// [m], how many steps of history are kept for sample() calls slightly in the past [steps].
constexpr double kLookAhead_m = 0.5;
constexpr std::size_t kWindowSteps = 2000;

double wrap(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace

// ---- static ----
StaticTrajectory::StaticTrajectory(const Eigen::Vector3d& position_W, double yaw_rad) {
  requireFinite("static.position", position_W);
  requireFinite("static.yaw", yaw_rad);
  s_.position_W = position_W;
  s_.yaw_rad = wrap(yaw_rad);
}

TrajectorySample StaticTrajectory::sample(double /*t_s*/) { return s_; }

// ---- waypoints ----
WaypointTrajectory::WaypointTrajectory(std::vector<Eigen::Vector3d> pts, double speed, double dwell, bool loop)
    : loop_(loop) {
  if (pts.size() < 2) throw std::invalid_argument("waypoints.points needs at least 2 waypoints");
  for (std::size_t i = 0; i < pts.size(); ++i) requireFinite("waypoints.points[" + std::to_string(i) + "]", pts[i]);
  requirePositive("waypoints.speed", speed);
  requireNonNegative("waypoints.dwell", dwell);
  if (loop) pts.push_back(pts.front());
  double t = 0.0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector3d d = pts[i + 1] - pts[i];
    if (d.norm() < 1e-9) {
      throw std::invalid_argument("waypoints.points[" + std::to_string(i) + "] and the next are identical");
    }
    legs_.push_back({pts[i], pts[i + 1], t, d.norm() / speed, std::atan2(d.y(), d.x())});
    t += d.norm() / speed + dwell;
  }
  period_s_ = t;
}

TrajectorySample WaypointTrajectory::sample(double t) {
  t = std::max(0.0, t);
  if (loop_) {
    t = std::fmod(t, period_s_);
  } else if (t >= period_s_) {
    TrajectorySample s;
    s.position_W = legs_.back().to;
    s.yaw_rad = legs_.back().yaw;
    return s;
  }
  auto it = std::upper_bound(legs_.begin(), legs_.end(), t, [](double v, const Leg& l) { return v < l.start_s; });
  const Leg& leg = *(it - 1);
  TrajectorySample s;
  s.yaw_rad = leg.yaw;
  const double u = t - leg.start_s;
  if (u < leg.move_s) {
    const Eigen::Vector3d d = leg.to - leg.from;
    s.position_W = leg.from + d * (u / leg.move_s);
    s.velocity_W = d / leg.move_s;
  } else {
    s.position_W = leg.to;  // dwelling
  }
  return s;
}

std::unique_ptr<WaypointTrajectory> makeRectangle(const Eigen::Vector3d& c, double sx, double sy, double speed,
                                                  double dwell) {
  requirePositive("rectangle.size.x", sx);
  requirePositive("rectangle.size.y", sy);
  const double hx = 0.5 * sx, hy = 0.5 * sy;
  std::vector<Eigen::Vector3d> pts = {c + Eigen::Vector3d(-hx, -hy, 0), c + Eigen::Vector3d(hx, -hy, 0),
                                      c + Eigen::Vector3d(hx, hy, 0), c + Eigen::Vector3d(-hx, hy, 0)};
  return std::make_unique<WaypointTrajectory>(pts, speed, dwell, true);
}

// ---- circle ----
CircleTrajectory::CircleTrajectory(const Eigen::Vector3d& c, double radius, double speed, bool clockwise,
                                   double phase)
    : c_(c), r_(radius), w_(0.0), phase_(phase) {
  requireFinite("circle.center", c);
  requirePositive("circle.radius", radius);
  requirePositive("circle.speed", speed);
  requireFinite("circle.phase", phase);
  w_ = (clockwise ? -1.0 : 1.0) * speed / radius;
}

TrajectorySample CircleTrajectory::sample(double t) {
  t = std::max(0.0, t);
  const double a = phase_ + w_ * t;
  TrajectorySample s;
  s.position_W = c_ + r_ * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  s.velocity_W = r_ * w_ * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
  s.yaw_rad = std::atan2(s.velocity_W.y(), s.velocity_W.x());
  s.yaw_rate_radps = w_;
  return s;
}

// ---- figure eight ----
FigureEightTrajectory::FigureEightTrajectory(const Eigen::Vector3d& c, double a, double b, double period)
    : c_(c), a_(a), b_(b), w_(0.0) {
  requireFinite("figure_eight.center", c);
  requirePositive("figure_eight.half_size.x", a);
  requirePositive("figure_eight.half_size.y", b);
  requirePositive("figure_eight.period", period);
  w_ = 2.0 * M_PI / period;
}

TrajectorySample FigureEightTrajectory::sample(double t) {
  t = std::max(0.0, t);
  const double wt = w_ * t;
  TrajectorySample s;
  s.position_W = c_ + Eigen::Vector3d(a_ * std::sin(wt), b_ * std::sin(2.0 * wt), 0.0);
  const double vx = a_ * w_ * std::cos(wt), vy = 2.0 * b_ * w_ * std::cos(2.0 * wt);
  const double ax = -a_ * w_ * w_ * std::sin(wt), ay = -4.0 * b_ * w_ * w_ * std::sin(2.0 * wt);
  s.velocity_W = Eigen::Vector3d(vx, vy, 0.0);
  s.yaw_rad = std::atan2(vy, vx);
  s.yaw_rate_radps = (vx * ay - vy * ax) / (vx * vx + vy * vy);  // the speed never reaches zero
  return s;
}

// ---- walking person ----
void WalkingPersonConfig::validate() const {
  requireFinite("walking_person.start", start_W);
  requireFinite("walking_person.heading", start_heading_rad);
  for (int i = 0; i < 2; ++i) {
    requireFinite("walking_person.area_min", area_min_W[i]);
    requireFinite("walking_person.area_max", area_max_W[i]);
    if (!(area_max_W[i] - area_min_W[i] > 2.0 * kLookAhead_m)) {
      throw std::invalid_argument("walking_person.area_max must exceed area_min by more than 1 m on each axis");
    }
    if (start_W[i] < area_min_W[i] || start_W[i] > area_max_W[i]) {
      throw std::invalid_argument("walking_person.start must lie inside [area_min, area_max]");
    }
  }
  requirePositive("walking_person.speed_min", speed_min_mps);
  requirePositive("walking_person.speed_max", speed_max_mps);
  if (speed_min_mps > speed_max_mps) throw std::invalid_argument("walking_person.speed_min must be <= speed_max");
  requirePositive("walking_person.accel_max", accel_max_mps2);
  requirePositive("walking_person.stop_decel", stop_decel_mps2);
  requirePositive("walking_person.turn_rate_max", turn_rate_max_radps);
  requireNonNegative("walking_person.turn_noise", turn_noise);
  requireNonNegative("walking_person.speed_change_rate", speed_change_rate_hz);
  requireNonNegative("walking_person.pause_rate", pause_rate_hz);
  requireNonNegative("walking_person.stop_rate", stop_rate_hz);
  requireNonNegative("walking_person.pause_min", pause_min_s);
  if (!(pause_max_s >= pause_min_s)) throw std::invalid_argument("walking_person.pause_max must be >= pause_min");
}

WalkingPersonTrajectory::WalkingPersonTrajectory(const WalkingPersonConfig& config) : cfg_(config) {
  cfg_.validate();
  restart();
}

void WalkingPersonTrajectory::restart() {
  rng_.seed(cfg_.seed);
  state_.p = cfg_.start_W.head<2>();
  state_.heading = wrap(cfg_.start_heading_rad);
  state_.speed = 0.0;
  state_.turn_rate = 0.0;
  state_.cruise = std::uniform_real_distribution<double>(cfg_.speed_min_mps, cfg_.speed_max_mps)(rng_);
  state_.stand_left = 0.0;
  state_.mode = Mode::kWalk;
  steps_done_ = 0;
  window_start_ = 0;
  window_.assign(1, toSample(state_));
}

TrajectorySample WalkingPersonTrajectory::toSample(const State& s) const {
  TrajectorySample out;
  out.position_W = Eigen::Vector3d(s.p.x(), s.p.y(), cfg_.start_W.z());
  out.velocity_W = Eigen::Vector3d(s.speed * std::cos(s.heading), s.speed * std::sin(s.heading), 0.0);
  out.yaw_rad = s.heading;
  out.yaw_rate_radps = s.turn_rate;
  return out;
}

void WalkingPersonTrajectory::step() {
  const double dt = kStep_s;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  State& s = state_;
  // Draws happen every step in the same order whatever the mode, so the stream stays aligned.
  const double u_speed = uni(rng_), u_pause = uni(rng_), u_stop = uni(rng_), g_turn = gauss(rng_);
  const double u_cruise = uni(rng_), u_stand = uni(rng_);
  const double stand_s = cfg_.pause_min_s + u_stand * (cfg_.pause_max_s - cfg_.pause_min_s);

  switch (s.mode) {
    case Mode::kWalk:
      if (u_stop < cfg_.stop_rate_hz * dt) {
        s.mode = Mode::kBraking;
        s.stand_left = stand_s;
      } else if (u_pause < cfg_.pause_rate_hz * dt) {
        s.mode = Mode::kSlowing;
        s.stand_left = stand_s;
      } else if (u_speed < cfg_.speed_change_rate_hz * dt) {
        s.cruise = cfg_.speed_min_mps + u_cruise * (cfg_.speed_max_mps - cfg_.speed_min_mps);
      }
      break;
    case Mode::kStanding:
      s.stand_left -= dt;
      if (s.stand_left <= 0.0) s.mode = Mode::kWalk;
      break;
    default:
      break;
  }

  // Heading: a bounded random walk of the turn rate, overridden near the area boundary by a turn toward
  // the area centre (slowing to the minimum speed to turn tightly). Standing still, nobody turns.
  const Eigen::Vector2d dir(std::cos(s.heading), std::sin(s.heading));
  const double look = kLookAhead_m + 2.0 * s.speed / cfg_.turn_rate_max_radps;
  const Eigen::Vector2d ahead = s.p + look * dir;
  const bool leaving = (ahead.array() < cfg_.area_min_W.array()).any() || (ahead.array() > cfg_.area_max_W.array()).any();

  // Speed toward its set point within the acceleration limit of the mode.
  const double goal = s.mode == Mode::kWalk ? (leaving ? cfg_.speed_min_mps : s.cruise) : 0.0;
  const double limit = (s.mode == Mode::kBraking ? cfg_.stop_decel_mps2 : cfg_.accel_max_mps2) * dt;
  s.speed += std::clamp(goal - s.speed, -limit, limit);
  if ((s.mode == Mode::kSlowing || s.mode == Mode::kBraking) && s.speed <= 0.0) {
    s.speed = 0.0;
    s.mode = Mode::kStanding;
  }

  if (s.speed <= 0.0) {
    s.turn_rate = 0.0;
  } else if (leaving) {
    const Eigen::Vector2d to_centre = 0.5 * (cfg_.area_min_W + cfg_.area_max_W) - s.p;
    const double err = wrap(std::atan2(to_centre.y(), to_centre.x()) - s.heading);
    s.turn_rate = std::copysign(cfg_.turn_rate_max_radps, err);
  } else {
    s.turn_rate += cfg_.turn_noise * std::sqrt(dt) * g_turn - 0.5 * s.turn_rate * dt;
  }
  s.turn_rate = std::clamp(s.turn_rate, -cfg_.turn_rate_max_radps, cfg_.turn_rate_max_radps);
  s.heading = wrap(s.heading + s.turn_rate * dt);
  // Safety net: at the boundary the person slides along it (never observed with the look-ahead above).
  s.p += s.speed * dt * Eigen::Vector2d(std::cos(s.heading), std::sin(s.heading));
  s.p = s.p.cwiseMax(cfg_.area_min_W).cwiseMin(cfg_.area_max_W);
  ++steps_done_;
}

TrajectorySample WalkingPersonTrajectory::sample(double t) {
  t = std::max(0.0, t);
  const std::size_t k = static_cast<std::size_t>(std::floor(t / kStep_s));
  if (k < window_start_) restart();  // asked for the past beyond the window: replay deterministically
  while (steps_done_ < k + 1) {
    step();
    window_.push_back(toSample(state_));
    if (window_.size() > 2 * kWindowSteps) {  // drop in chunks: amortised O(1) per step
      const std::size_t drop = window_.size() - kWindowSteps;
      window_.erase(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(drop));
      window_start_ += drop;
    }
  }
  const TrajectorySample& a = window_[k - window_start_];
  const TrajectorySample& b = window_[k + 1 - window_start_];
  const double u = t / kStep_s - static_cast<double>(k);
  TrajectorySample s;
  s.position_W = (1.0 - u) * a.position_W + u * b.position_W;
  // Velocity of the interpolated path, so integrating velocity reproduces position exactly.
  s.velocity_W = (b.position_W - a.position_W) / kStep_s;
  s.yaw_rad = wrap(a.yaw_rad + u * wrap(b.yaw_rad - a.yaw_rad));
  s.yaw_rate_radps = b.yaw_rate_radps;
  return s;
}

}  // namespace pf_tracker
