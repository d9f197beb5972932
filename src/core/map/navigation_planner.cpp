#include "pf_tracker/core/map/navigation_planner.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <chrono>
#include <cmath>
#include <vector>

namespace pf_tracker {
namespace {
double nowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

NavigationPlanner::NavigationPlanner(const NavigationConfig& config,
                                     std::function<double(const Eigen::Vector2d&, double)> clearance_m,
                                     double rate_hz)
    : config_(config), clearance_m_(std::move(clearance_m)), period_s_(0.0) {
  config_.validate();
  requirePositive("NavigationPlanner rate_hz", rate_hz);
  period_s_ = 1.0 / rate_hz;
  thread_ = std::thread([this] { run(); });
}

NavigationPlanner::~NavigationPlanner() {
  stop_ = true;
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void NavigationPlanner::setGoal(const std::string& drone, const Eigen::Vector3d& goal_W,
                                const Eigen::Vector3d& position_W) {
  if (!goal_W.allFinite() || !position_W.allFinite()) return;  // never plan toward a bad goal
  bool moved = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Drone& d = drones_[drone];
    moved = !d.has_goal || !d.plan || d.plan->goalMoved(goal_W.head<2>());
    d.has_goal = true;
    d.goal_W = goal_W;
    d.position_W = position_W;
  }
  if (moved) wake_.notify_all();
}

void NavigationPlanner::clearGoal(const std::string& drone) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = drones_.find(drone);
  if (it != drones_.end()) {
    it->second.has_goal = false;
    it->second.plan.reset();
  }
}

void NavigationPlanner::mapChanged() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    map_dirty_ = true;
  }
  wake_.notify_all();
}

NavigationWaypoint NavigationPlanner::waypoint(const std::string& drone, const Eigen::Vector3d& position_W) const {
  std::shared_ptr<const NavigationFunction> plan;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = drones_.find(drone);
    if (it == drones_.end() || !it->second.has_goal) return NavigationWaypoint();
    plan = it->second.plan;
  }
  if (!plan) return NavigationWaypoint();
  return plan->waypoint(position_W.head<2>());
}

void NavigationPlanner::run() {
  std::unique_ptr<NavigationFunction> base;  // the clearance grid, no plan
  double base_z = 0.0;
  while (!stop_) {
    // What to do this cycle, under the lock; the work itself without it.
    bool rebuild = false;
    double z = base_z;
    std::vector<std::pair<std::string, Drone>> todo;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait_for(lock, std::chrono::duration<double>(period_s_ * 0.5));
      if (stop_) break;
      const double now = nowSeconds();
      for (auto& kv : drones_) {
        Drone& d = kv.second;
        if (!d.has_goal) continue;
        if (!base || map_dirty_ || !d.plan || d.plan->goalMoved(d.goal_W.head<2>()) || now - d.planned_at_s >= period_s_) {
          todo.emplace_back(kv.first, d);
          z = d.goal_W.z();
        }
      }
      rebuild = (map_dirty_ || !base || std::abs(z - base_z) > 0.25) && !todo.empty();
      if (rebuild) map_dirty_ = false;
    }
    if (todo.empty()) continue;
    if (rebuild) {
      const double slab_z = z;
      base = std::make_unique<NavigationFunction>(
          config_, [this, slab_z](const Eigen::Vector2d& p) { return clearance_m_(p, slab_z); });
      base_z = slab_z;
    }
    for (auto& job : todo) {
      // Start from the drone's previous plan (its path gives the hysteresis), else from the bare grid.
      std::shared_ptr<const NavigationFunction> previous = job.second.plan;
      auto next = std::make_shared<NavigationFunction>(previous && !rebuild ? *previous : *base);
      const Eigen::Vector2d from = job.second.position_W.head<2>();
      next->plan(job.second.goal_W.head<2>(), &from);
      ++plans_;
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = drones_.find(job.first);
      if (it != drones_.end() && it->second.has_goal) {
        it->second.plan = next;
        it->second.planned_at_s = nowSeconds();
      }
    }
  }
}

}  // namespace pf_tracker
