// Trajectories for simulated targets and moving obstacles (target_sim). Every trajectory is a
// deterministic function of the trajectory time t [s] (t = 0 at start/reset; pausing freezes t), so a
// run is reproducible and a reset replays it exactly. Positions and velocities in the world frame W.
#pragma once

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace pf_tracker {

struct TrajectorySample {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
  double yaw_rad = 0.0;                                  ///< heading about W z [rad]
  double yaw_rate_radps = 0.0;                           ///< [rad/s]
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// State at trajectory time t_s (values below 0 are treated as 0). Non-const because some
  /// trajectories generate their path lazily; the result depends only on t_s and the configuration.
  virtual TrajectorySample sample(double t_s) = 0;
};

/// Stands still at position_W, facing yaw_rad.
class StaticTrajectory : public Trajectory {
 public:
  StaticTrajectory(const Eigen::Vector3d& position_W, double yaw_rad);
  TrajectorySample sample(double t_s) override;

 private:
  TrajectorySample s_;
};

/// Straight segments between waypoints at constant speed, facing the direction of travel, waiting
/// dwell_s at each waypoint. loop: return to the first waypoint and repeat; otherwise stop at the last.
class WaypointTrajectory : public Trajectory {
 public:
  /// Throws std::invalid_argument for fewer than 2 waypoints, non-finite values, speed <= 0, dwell < 0,
  /// or two consecutive identical waypoints.
  WaypointTrajectory(std::vector<Eigen::Vector3d> waypoints_W, double speed_mps, double dwell_s, bool loop);
  TrajectorySample sample(double t_s) override;
  /// Duration of one pass (loop: one full lap) [s].
  double period() const { return period_s_; }

 private:
  struct Leg {
    Eigen::Vector3d from, to;
    double start_s, move_s, yaw;
  };
  std::vector<Leg> legs_;
  double period_s_ = 0.0;
  bool loop_ = true;
};

/// The paper's Fig. 8 experiment: a target carried around a rectangle (size_x by size_y [m], centred at
/// center_W, counter-clockwise from the corner (-x, -y)). The paper gives no dimensions; the default
/// 3 m x 2 m at 0.4 m/s fits a lab like the paper's and a walking pace of a carried target.
std::unique_ptr<WaypointTrajectory> makeRectangle(const Eigen::Vector3d& center_W, double size_x_m,
                                                  double size_y_m, double speed_mps, double dwell_s);

/// Circle of radius_m about center_W at constant speed; counter-clockwise unless clockwise. phase_rad is
/// the angle of the start point.
class CircleTrajectory : public Trajectory {
 public:
  CircleTrajectory(const Eigen::Vector3d& center_W, double radius_m, double speed_mps, bool clockwise,
                   double phase_rad);
  TrajectorySample sample(double t_s) override;

 private:
  Eigen::Vector3d c_;
  double r_, w_, phase_;
};

/// Figure eight x = cx + a sin(w t), y = cy + b sin(2 w t), w = 2 pi / period_s.
class FigureEightTrajectory : public Trajectory {
 public:
  FigureEightTrajectory(const Eigen::Vector3d& center_W, double half_x_m, double half_y_m, double period_s);
  TrajectorySample sample(double t_s) override;

 private:
  Eigen::Vector3d c_;
  double a_, b_, w_;
};

/// A walking person: seeded random walk with speed, acceleration and turn-rate limits inside an area,
/// with pauses (slowing down gently) and sudden stops (braking hard), both followed by standing still.
struct WalkingPersonConfig {
  Eigen::Vector3d start_W = Eigen::Vector3d(0.0, 0.0, 1.0);  ///< start; z is the marker height [m]
  double start_heading_rad = 0.0;
  Eigen::Vector2d area_min_W = Eigen::Vector2d(-2.0, -2.0);   ///< walking area corners [m]
  Eigen::Vector2d area_max_W = Eigen::Vector2d(2.0, 2.0);
  double speed_min_mps = 0.3;        ///< cruise speed is drawn in [min, max] [m/s]
  double speed_max_mps = 1.4;
  double accel_max_mps2 = 1.0;       ///< normal acceleration/deceleration limit [m/s^2]
  double stop_decel_mps2 = 5.0;      ///< sudden-stop deceleration [m/s^2]
  double turn_rate_max_radps = 1.2;  ///< heading rate limit [rad/s]
  double turn_noise = 1.5;           ///< heading-rate random walk intensity [rad/s^1.5]
  double speed_change_rate_hz = 0.2; ///< how often a new cruise speed is drawn [1/s]
  double pause_rate_hz = 0.05;       ///< pauses per second of walking [1/s]
  double stop_rate_hz = 0.03;        ///< sudden stops per second of walking [1/s]
  double pause_min_s = 1.0, pause_max_s = 3.0;  ///< standing time after a pause or stop [s]
  std::uint32_t seed = 1;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class WalkingPersonTrajectory : public Trajectory {
 public:
  explicit WalkingPersonTrajectory(const WalkingPersonConfig& config);
  TrajectorySample sample(double t_s) override;
  static constexpr double kStep_s = 0.01;  ///< integration step of the walk [s]

 private:
  enum class Mode { kWalk, kSlowing, kBraking, kStanding };
  struct State {
    Eigen::Vector2d p;
    double heading, speed, turn_rate, cruise, stand_left;
    Mode mode;
  };
  void restart();
  void step();
  TrajectorySample toSample(const State& s) const;

  WalkingPersonConfig cfg_;
  std::mt19937 rng_;
  State state_{};
  std::size_t steps_done_ = 0;           // index of state_
  std::vector<TrajectorySample> window_; // samples for steps [window_start_, steps_done_]
  std::size_t window_start_ = 0;
};

/// Builds a trajectory from YAML. `type` is one of: static {position, yaw}; waypoints {points, speed,
/// dwell, loop}; rectangle {center, size: [x, y], speed, dwell}; circle {center, radius, speed,
/// clockwise, phase}; figure_eight {center, half_size: [a, b], period}; walking_person {start, heading,
/// area_min, area_max, speed_min, speed_max, accel_max, stop_decel, turn_rate_max, turn_noise,
/// speed_change_rate, pause_rate, stop_rate, pause_min, pause_max, seed}. Units SI (m, s, rad).
/// Throws std::invalid_argument naming the type or key that is missing, unknown or malformed.
std::unique_ptr<Trajectory> makeTrajectory(const YAML::Node& node);

}  // namespace pf_tracker
