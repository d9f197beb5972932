// Which drone takes which formation slot: the assignment of minimum total SQUARED travel (CAPT,
// Turpin et al. 2014), solved exactly by the Hungarian algorithm (O(n^3), 100 drones in ~1 ms).
//
// Why squared and not plain distance: for the squared-travel optimum every pair (i, j) satisfies
// (x_i - x_j) . (g_i - g_j) >= 0, so on synchronised straight lines from the starts x to the goals g
// the pair's distance never drops below min(|x_i - x_j|, |g_i - g_j|) / sqrt(2): the drones never
// swap through each other (test_slot_assignment checks this law on random fleets). Pure C++ + Eigen.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace pf_tracker {

/// result[i] = the slot of drone i, distinct, in [0, slots.size()). Requires drones.size() <=
/// slots.size() (the extra slots stay empty). Throws std::invalid_argument on more drones than slots
/// or a non-finite position ("drones[2] must be finite").
std::vector<int> assignSlotsMinSquaredTravel(const std::vector<Eigen::Vector3d>& drones_W,
                                             const std::vector<Eigen::Vector3d>& slots_W);

/// Sum over drones of |drone - slot|^2 for an assignment [m^2].
double totalSquaredTravel(const std::vector<Eigen::Vector3d>& drones_W, const std::vector<Eigen::Vector3d>& slots_W,
                          const std::vector<int>& assignment);

/// The smallest distance between any two drones moving on synchronised straight lines from their
/// starts to their assigned slots (both at the same fraction of the way at every instant) [m].
double minSynchronisedSeparation(const std::vector<Eigen::Vector3d>& drones_W,
                                 const std::vector<Eigen::Vector3d>& slots_W, const std::vector<int>& assignment);

}  // namespace pf_tracker
