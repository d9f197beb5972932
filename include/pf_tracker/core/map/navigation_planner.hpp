// The navigation function of every drone, replanned in a background thread (SAFETY.md section 4):
// one clearance grid of the static map at flight height (rebuilt when the map changes), one wavefront
// per drone toward its current goal, replanned at rate_hz and as soon as the goal moves a cell. The
// control path only reads the latest plan (waypoint(): a few microseconds, never waits for a plan).
// Pure C++, no ROS; thread-safe. The thread is stopped and joined by the destructor.
#pragma once

#include "pf_tracker/core/map/navigation_function.hpp"

#include <Eigen/Core>

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace pf_tracker {

class NavigationPlanner {
 public:
  /// clearance_m(p, z): distance from (p, z) to the nearest STATIC obstacle surface [m] (called from
  /// the planner's thread; it must lock what it reads). Throws std::invalid_argument for a bad config
  /// or rate_hz <= 0.
  NavigationPlanner(const NavigationConfig& config,
                    std::function<double(const Eigen::Vector2d&, double)> clearance_m, double rate_hz);
  ~NavigationPlanner();
  NavigationPlanner(const NavigationPlanner&) = delete;
  NavigationPlanner& operator=(const NavigationPlanner&) = delete;

  /// The drone's goal (the standoff point it tracks) and where it is now.
  void setGoal(const std::string& drone, const Eigen::Vector3d& goal_W, const Eigen::Vector3d& position_W);
  /// The drone has no goal (not tracking): waypoint() becomes invalid for it.
  void clearGoal(const std::string& drone);
  /// The static map changed: the clearance grid is rebuilt before the next plans.
  void mapChanged();
  /// The carrot of the drone's latest plan (invalid when none yet, or the drone is not connected).
  NavigationWaypoint waypoint(const std::string& drone, const Eigen::Vector3d& position_W) const;
  /// Plans made so far (for tests).
  long plans() const { return plans_.load(); }

 private:
  struct Drone {
    bool has_goal = false;
    Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
    Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
    std::shared_ptr<const NavigationFunction> plan;  // latest, read by waypoint()
    double planned_at_s = -1e9;
  };
  void run();

  NavigationConfig config_;
  std::function<double(const Eigen::Vector2d&, double)> clearance_m_;
  double period_s_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::string, Drone> drones_;
  bool map_dirty_ = true;
  std::atomic<bool> stop_{false};
  std::atomic<long> plans_{0};
  std::thread thread_;
};

}  // namespace pf_tracker
