#include "pf_tracker/core/fleet/slot_assignment.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pf_tracker {

namespace {
// Hungarian algorithm (shortest augmenting paths with potentials), rows <= cols, cost row-major.
// Returns the column of each row. Exact; O(rows^2 cols).
std::vector<int> hungarian(const std::vector<double>& cost, int rows, int cols) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(rows + 1, 0.0), v(cols + 1, 0.0);
  std::vector<int> p(cols + 1, 0), way(cols + 1, 0);  // p[j] = row (1-based) matched to column j
  for (int i = 1; i <= rows; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(cols + 1, inf);
    std::vector<char> used(cols + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= cols; ++j) {
        if (used[j]) continue;
        const double cur = cost[(i0 - 1) * cols + (j - 1)] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= cols; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> result(rows, -1);
  for (int j = 1; j <= cols; ++j) {
    if (p[j] != 0) result[p[j] - 1] = j - 1;
  }
  return result;
}
}  // namespace

std::vector<int> assignSlotsMinSquaredTravel(const std::vector<Eigen::Vector3d>& drones_W,
                                             const std::vector<Eigen::Vector3d>& slots_W) {
  if (drones_W.size() > slots_W.size()) {
    throw std::invalid_argument("slot assignment: " + std::to_string(drones_W.size()) + " drones but only " +
                                std::to_string(slots_W.size()) + " slots");
  }
  for (std::size_t i = 0; i < drones_W.size(); ++i) requireFinite("drones[" + std::to_string(i) + "]", drones_W[i]);
  for (std::size_t j = 0; j < slots_W.size(); ++j) requireFinite("slots[" + std::to_string(j) + "]", slots_W[j]);
  if (drones_W.empty()) return {};
  const int rows = static_cast<int>(drones_W.size());
  const int cols = static_cast<int>(slots_W.size());
  std::vector<double> cost(static_cast<std::size_t>(rows) * cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) cost[i * cols + j] = (drones_W[i] - slots_W[j]).squaredNorm();
  }
  return hungarian(cost, rows, cols);
}

double totalSquaredTravel(const std::vector<Eigen::Vector3d>& drones_W, const std::vector<Eigen::Vector3d>& slots_W,
                          const std::vector<int>& assignment) {
  double sum = 0.0;
  for (std::size_t i = 0; i < assignment.size(); ++i) sum += (drones_W[i] - slots_W.at(assignment[i])).squaredNorm();
  return sum;
}

double minSynchronisedSeparation(const std::vector<Eigen::Vector3d>& drones_W,
                                 const std::vector<Eigen::Vector3d>& slots_W, const std::vector<int>& assignment) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < assignment.size(); ++i) {
    for (std::size_t j = i + 1; j < assignment.size(); ++j) {
      // relative position r(t) = a + t (b - a), t in [0, 1]: minimise |r| in closed form
      const Eigen::Vector3d a = drones_W[i] - drones_W[j];
      const Eigen::Vector3d b = slots_W.at(assignment[i]) - slots_W.at(assignment[j]);
      const Eigen::Vector3d d = b - a;
      const double dd = d.squaredNorm();
      const double t = dd > 1e-12 ? std::clamp(-a.dot(d) / dd, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * d).norm());
    }
  }
  return best;
}

}  // namespace pf_tracker
