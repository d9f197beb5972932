// A navigation function over the obstacle map (SAFETY.md section 4): a grid wavefront (Dijkstra) from
// the goal through the cells with enough clearance, on a 2-D slab at flight height. Every free cell
// connected to the goal has a neighbour with a lower cost, so following it descends to the goal with
// no local minimum: U-shapes and broad walls are gone around, gaps too narrow for hull + margin are
// not entered. The paper's field then attracts to a carrot a fixed look-ahead along that descent
// when the straight line to the goal is blocked (a swept test against the inflated map), and to the
// goal itself when it is clear. Hysteresis: the cells near the previous path cost less, so a goal
// that moves a little does not flip the way around an obstacle.
// Pure C++ + Eigen, no ROS. Not thread-safe: the caller plans in its own thread and copies.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace pf_tracker {

struct NavigationConfig {
  Eigen::Vector2d min_W = Eigen::Vector2d(-6.0, -5.0);  ///< slab corner, world frame [m]
  Eigen::Vector2d max_W = Eigen::Vector2d(6.0, 5.0);    ///< [m]
  double resolution_m = 0.1;                            ///< cell size [m]
  /// A cell is free when the clearance of its centre is at least this + half a cell diagonal (a free
  /// centre does not make the edge to its neighbour free): hull radius + safety margin [m].
  double required_clearance_m = 0.8;
  /// Step cost = length * (1 + clearance_weight_m / clearance): keeps the path off the walls [m].
  double clearance_weight_m = 0.3;
  double lookahead_m = 1.0;  ///< carrot distance along the descent [m]
  /// Cells within 2 cells of the previous path cost (1 - hysteresis) times as much [-].
  double hysteresis = 0.2;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// What the field should attract to.
struct NavigationWaypoint {
  bool valid = false;    ///< false: no plan, or the drone is not connected to the goal (use the goal)
  bool direct = false;   ///< the straight line to the goal is clear: the carrot is the goal itself
  Eigen::Vector2d carrot_W = Eigen::Vector2d::Zero();  ///< [m]
  double cost_to_go = 0.0;  ///< navigation cost from the drone's cell [m-equivalent]
};

class NavigationFunction {
 public:
  /// clearance_m(p): distance from the point p (flight height) to the nearest obstacle surface [m].
  /// Samples it at every cell centre. Throws std::invalid_argument (config, or a grid over 4e6 cells).
  NavigationFunction(const NavigationConfig& config, const std::function<double(const Eigen::Vector2d&)>& clearance_m);

  const NavigationConfig& config() const { return config_; }

  /// Wavefront from goal_W (snapped to the nearest free cell). Returns false when no free cell is
  /// within 1 m of the goal (then waypoint() is invalid). from_W (optional): the drone's position;
  /// the path from there is favoured by the NEXT plan (hysteresis).
  bool plan(const Eigen::Vector2d& goal_W, const Eigen::Vector2d* from_W = nullptr);
  bool hasPlan() const { return has_plan_; }
  /// The goal of the last plan (as given) [m].
  const Eigen::Vector2d& plannedGoal() const { return goal_W_; }
  /// True when the goal moved at least one cell since the last plan (the caller replans then).
  bool goalMoved(const Eigen::Vector2d& goal_W) const;

  /// The carrot for a drone at position_W; invalid when the drone or the goal is outside the slab.
  NavigationWaypoint waypoint(const Eigen::Vector2d& position_W) const;

  /// The segment a-b keeps required_clearance_m everywhere (sampled every half cell).
  bool segmentClear(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W) const;

  bool isFree(const Eigen::Vector2d& p_W) const;
  int cols() const { return nx_; }
  int rows() const { return ny_; }

 private:
  int index(int ix, int iy) const { return iy * nx_ + ix; }
  bool cellOf(const Eigen::Vector2d& p, int* ix, int* iy) const;
  Eigen::Vector2d center(int ix, int iy) const;
  int nearestFree(int ix, int iy, int max_radius_cells) const;
  double clearanceAt(const Eigen::Vector2d& p) const;  // bilinear-free: the cell's sampled value

  NavigationConfig config_;
  int nx_ = 0, ny_ = 0;
  std::vector<float> clearance_;  // per cell [m]
  std::vector<char> free_;
  std::vector<float> cost_;        // cost to go; +inf unreachable
  std::vector<char> near_path_;    // hysteresis mask of the previous path
  bool has_plan_ = false;
  Eigen::Vector2d goal_W_ = Eigen::Vector2d::Zero();
  int goal_cell_ = -1;
};

}  // namespace pf_tracker
