#include "pf_tracker/core/map/navigation_function.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

namespace pf_tracker {
namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kNeighbours[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
constexpr double kSnapRadius_m = 1.0;
}  // namespace

void NavigationConfig::validate() const {
  requireFinite("NavigationConfig.min_W.x", min_W.x());
  requireFinite("NavigationConfig.min_W.y", min_W.y());
  requireFinite("NavigationConfig.max_W.x", max_W.x());
  requireFinite("NavigationConfig.max_W.y", max_W.y());
  if (!(max_W.x() > min_W.x()) || !(max_W.y() > min_W.y())) {
    throw std::invalid_argument("NavigationConfig.max_W must exceed min_W on both axes");
  }
  requirePositive("NavigationConfig.resolution_m", resolution_m);
  requireNonNegative("NavigationConfig.required_clearance_m", required_clearance_m);
  requireNonNegative("NavigationConfig.clearance_weight_m", clearance_weight_m);
  requirePositive("NavigationConfig.lookahead_m", lookahead_m);
  requireInRange("NavigationConfig.hysteresis", hysteresis, 0.0, 0.9);
}

NavigationFunction::NavigationFunction(const NavigationConfig& config,
                                       const std::function<double(const Eigen::Vector2d&)>& clearance_m)
    : config_(config) {
  config_.validate();
  nx_ = static_cast<int>(std::ceil((config_.max_W.x() - config_.min_W.x()) / config_.resolution_m));
  ny_ = static_cast<int>(std::ceil((config_.max_W.y() - config_.min_W.y()) / config_.resolution_m));
  if (static_cast<double>(nx_) * ny_ > 4e6) throw std::invalid_argument("NavigationConfig: grid over 4e6 cells");
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  clearance_.resize(n);
  free_.resize(n);
  cost_.assign(n, kInf);
  near_path_.assign(n, 0);
  const double need = config_.required_clearance_m + 0.5 * std::sqrt(2.0) * config_.resolution_m;
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const double c = clearance_m(center(ix, iy));
      clearance_[index(ix, iy)] = static_cast<float>(c);
      free_[index(ix, iy)] = c >= need ? 1 : 0;
    }
  }
}

Eigen::Vector2d NavigationFunction::center(int ix, int iy) const {
  return config_.min_W + config_.resolution_m * Eigen::Vector2d(ix + 0.5, iy + 0.5);
}

bool NavigationFunction::cellOf(const Eigen::Vector2d& p, int* ix, int* iy) const {
  const Eigen::Vector2d q = (p - config_.min_W) / config_.resolution_m;
  *ix = static_cast<int>(std::floor(q.x()));
  *iy = static_cast<int>(std::floor(q.y()));
  const bool inside = *ix >= 0 && *iy >= 0 && *ix < nx_ && *iy < ny_;
  *ix = std::min(std::max(*ix, 0), nx_ - 1);
  *iy = std::min(std::max(*iy, 0), ny_ - 1);
  return inside;
}

double NavigationFunction::clearanceAt(const Eigen::Vector2d& p) const {
  int ix, iy;
  if (!cellOf(p, &ix, &iy)) return -1.0;  // outside the slab: never clear
  return clearance_[index(ix, iy)];
}

bool NavigationFunction::isFree(const Eigen::Vector2d& p_W) const {
  int ix, iy;
  return cellOf(p_W, &ix, &iy) && free_[index(ix, iy)];
}

int NavigationFunction::nearestFree(int ix, int iy, int max_radius_cells) const {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int r = 0; r <= max_radius_cells; ++r) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;  // the ring at Chebyshev distance r
        const int x = ix + dx, y = iy + dy;
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_ || !free_[index(x, y)]) continue;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best_d2) {
          best_d2 = d2;
          best = index(x, y);
        }
      }
    }
    if (best >= 0 && best_d2 <= double(r) * r) return best;  // nothing nearer can be in a later ring
  }
  return best;
}

bool NavigationFunction::goalMoved(const Eigen::Vector2d& goal_W) const {
  if (!has_plan_) return true;
  int ax, ay, bx, by;
  cellOf(goal_W, &ax, &ay);
  cellOf(goal_W_, &bx, &by);
  return ax != bx || ay != by;
}

bool NavigationFunction::plan(const Eigen::Vector2d& goal_W, const Eigen::Vector2d* from_W) {
  // The wavefront below uses near_path_ of the PREVIOUS plan (hysteresis); the new one is traced at the end.
  const int radius = static_cast<int>(std::ceil(kSnapRadius_m / config_.resolution_m));
  int gx, gy;
  cellOf(goal_W, &gx, &gy);
  const int g = nearestFree(gx, gy, radius);
  goal_W_ = goal_W;
  if (g < 0) {
    has_plan_ = false;
    return false;
  }
  goal_cell_ = g;
  std::fill(cost_.begin(), cost_.end(), kInf);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  cost_[g] = 0.0f;
  open.push({0.0f, g});
  const float res = static_cast<float>(config_.resolution_m);
  const float w = static_cast<float>(config_.clearance_weight_m);
  const float discount = static_cast<float>(1.0 - config_.hysteresis);
  while (!open.empty()) {
    const Item top = open.top();
    open.pop();
    const int c = top.second;
    if (top.first > cost_[c]) continue;
    const int cx = c % nx_, cy = c / nx_;
    for (const auto& nb : kNeighbours) {
      const int x = cx + nb[0], y = cy + nb[1];
      if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
      const int k = index(x, y);
      if (!free_[k]) continue;
      if (nb[0] != 0 && nb[1] != 0 && (!free_[index(cx + nb[0], cy)] || !free_[index(cx, cy + nb[1])])) continue;
      const float len = (nb[0] != 0 && nb[1] != 0) ? res * 1.41421356f : res;
      float step = len * (1.0f + w / std::max(clearance_[k], 1e-3f));
      if (near_path_[k]) step *= discount;
      const float next = cost_[c] + step;
      if (next < cost_[k]) {
        cost_[k] = next;
        open.push({next, k});
      }
    }
  }
  has_plan_ = true;
  // The new hysteresis mask: every cell within 2 cells of the descent from the drone to the goal.
  std::fill(near_path_.begin(), near_path_.end(), 0);
  if (from_W && config_.hysteresis > 0.0) {
    int fx, fy;
    cellOf(*from_W, &fx, &fy);
    int c = free_[index(fx, fy)] ? index(fx, fy) : nearestFree(fx, fy, radius);
    for (int guard = 0; c >= 0 && std::isfinite(cost_[c]) && guard < nx_ * ny_; ++guard) {
      const int cx = c % nx_, cy = c / nx_;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (x >= 0 && y >= 0 && x < nx_ && y < ny_) near_path_[index(x, y)] = 1;
        }
      }
      if (c == goal_cell_) break;
      int best = -1;
      float best_cost = cost_[c];
      for (const auto& nb : kNeighbours) {
        const int x = cx + nb[0], y = cy + nb[1];
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
        if (cost_[index(x, y)] < best_cost) {
          best_cost = cost_[index(x, y)];
          best = index(x, y);
        }
      }
      c = best;
    }
  }
  return true;
}

bool NavigationFunction::segmentClear(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W) const {
  const double len = (b_W - a_W).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * config_.resolution_m))));
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector2d p = a_W + (b_W - a_W) * (double(i) / n);
    if (clearanceAt(p) < config_.required_clearance_m) return false;
  }
  return true;
}

NavigationWaypoint NavigationFunction::waypoint(const Eigen::Vector2d& position_W) const {
  NavigationWaypoint w;
  if (!has_plan_) return w;
  const int radius = static_cast<int>(std::ceil(kSnapRadius_m / config_.resolution_m));
  int ix, iy, gx, gy;
  // Outside the slab there is no map to navigate by: invalid (the field goes for the goal).
  if (!cellOf(position_W, &ix, &iy) || !cellOf(goal_W_, &gx, &gy)) return w;
  int c = free_[index(ix, iy)] ? index(ix, iy) : nearestFree(ix, iy, radius);
  if (c < 0 || !std::isfinite(cost_[c])) return w;  // not connected to the goal
  w.valid = true;
  w.cost_to_go = cost_[c];
  if (segmentClear(position_W, goal_W_)) {
    w.direct = true;
    w.carrot_W = goal_W_;
    return w;
  }
  // Steepest descent for lookahead_m; it ends early at the goal cell.
  double travelled = 0.0;
  Eigen::Vector2d p = center(c % nx_, c / nx_);
  while (travelled < config_.lookahead_m && c != goal_cell_) {
    const int cx = c % nx_, cy = c / nx_;
    int best = -1;
    float best_cost = cost_[c];
    for (const auto& nb : kNeighbours) {
      const int x = cx + nb[0], y = cy + nb[1];
      if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
      const int k = index(x, y);
      if (cost_[k] < best_cost) {
        best_cost = cost_[k];
        best = k;
      }
    }
    if (best < 0) break;  // cannot happen for a connected cell other than the goal
    const Eigen::Vector2d q = center(best % nx_, best / nx_);
    travelled += (q - p).norm();
    p = q;
    c = best;
  }
  w.carrot_W = c == goal_cell_ && segmentClear(p, goal_W_) ? goal_W_ : p;
  return w;
}

}  // namespace pf_tracker
