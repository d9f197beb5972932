// The slot assignment: exact (equals brute force over every permutation), and the CAPT law that makes
// it swap-free (synchronised straight lines keep >= min(start, goal spacing) / sqrt(2)).
#include "pf_tracker/core/fleet/slot_assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

using namespace pf_tracker;

namespace {
double bruteForceBest(const std::vector<Eigen::Vector3d>& drones, const std::vector<Eigen::Vector3d>& slots) {
  std::vector<int> cols(slots.size());
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {  // every ordered choice of drones.size() slots (slots.size() <= 7 here)
    std::vector<int> a(cols.begin(), cols.begin() + static_cast<long>(drones.size()));
    best = std::min(best, totalSquaredTravel(drones, slots, a));
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

double minPairDistance(const std::vector<Eigen::Vector3d>& p, const std::vector<int>* pick = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = pick ? pick->size() : p.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector3d& a = pick ? p[(*pick)[i]] : p[i];
      const Eigen::Vector3d& b = pick ? p[(*pick)[j]] : p[j];
      best = std::min(best, (a - b).norm());
    }
  }
  return best;
}

std::vector<Eigen::Vector3d> randomPoints(std::mt19937& rng, int n, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 1.0);
  return p;
}
}  // namespace

TEST(SlotAssignment, EqualsBruteForceOnRandomFleets) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const int slots_n = 1 + trial % 7;
    const int drones_n = 1 + (trial / 7) % slots_n;
    const auto drones = randomPoints(rng, drones_n, 5.0);
    const auto slots = randomPoints(rng, slots_n, 5.0);
    const std::vector<int> a = assignSlotsMinSquaredTravel(drones, slots);
    ASSERT_EQ(a.size(), drones.size());
    std::set<int> distinct(a.begin(), a.end());
    EXPECT_EQ(distinct.size(), a.size()) << "a slot given twice";
    for (int s : a) EXPECT_TRUE(s >= 0 && s < slots_n);
    EXPECT_NEAR(totalSquaredTravel(drones, slots, a), bruteForceBest(drones, slots), 1e-9) << "trial " << trial;
  }
}

TEST(SlotAssignment, NeverSwapsThroughEachOther) {
  // CAPT: on synchronised straight lines the closest approach of any two drones is at least
  // min(start spacing, goal spacing) / sqrt(2). A non-optimal assignment breaks it (checked below).
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 9;
    const auto drones = randomPoints(rng, n, 6.0);
    const auto slots = randomPoints(rng, n, 6.0);
    const std::vector<int> a = assignSlotsMinSquaredTravel(drones, slots);
    const double bound = std::min(minPairDistance(drones), minPairDistance(slots, &a)) / std::sqrt(2.0);
    EXPECT_GE(minSynchronisedSeparation(drones, slots, a), bound - 1e-9) << "trial " << trial;
  }
}

TEST(SlotAssignment, TheSwapLawCanFail) {
  // Two drones that trade places head-on (the identity assignment is the crossing one) meet in the
  // middle; the minimum-travel assignment keeps them 2 m apart.
  const std::vector<Eigen::Vector3d> drones = {{-1, 0, 1}, {1, 0, 1}};
  const std::vector<Eigen::Vector3d> slots = {{1, 0.1, 1}, {-1, -0.1, 1}};
  EXPECT_LT(minSynchronisedSeparation(drones, slots, {0, 1}), 0.2);
  const std::vector<int> a = assignSlotsMinSquaredTravel(drones, slots);
  EXPECT_EQ(a, (std::vector<int>{1, 0}));
  EXPECT_GT(minSynchronisedSeparation(drones, slots, a), 1.9);
}

TEST(SlotAssignment, HundredDronesAreExactAgainstAGreedyLowerBoundCheck) {
  // At N = 100 brute force is impossible; the Hungarian optimum must be <= every single swap of it
  // (2-opt optimality) and <= a greedy nearest-slot assignment.
  std::mt19937 rng(3);
  const auto drones = randomPoints(rng, 100, 20.0);
  const auto slots = randomPoints(rng, 100, 20.0);
  const std::vector<int> a = assignSlotsMinSquaredTravel(drones, slots);
  const double best = totalSquaredTravel(drones, slots, a);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      std::vector<int> b = a;
      std::swap(b[i], b[j]);
      ASSERT_GE(totalSquaredTravel(drones, slots, b), best - 1e-9);
    }
  }
  std::vector<int> greedy;
  std::vector<bool> taken(slots.size(), false);
  for (const auto& d : drones) {
    int k = -1;
    for (std::size_t j = 0; j < slots.size(); ++j) {
      if (!taken[j] && (k < 0 || (d - slots[j]).squaredNorm() < (d - slots[k]).squaredNorm())) k = static_cast<int>(j);
    }
    taken[k] = true;
    greedy.push_back(k);
  }
  EXPECT_LT(best, totalSquaredTravel(drones, slots, greedy));
}

TEST(SlotAssignment, BadInputIsNamed) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 1}, {1, 0, 1}};
  const std::vector<Eigen::Vector3d> one = {{0, 0, 1}};
  EXPECT_THROW(assignSlotsMinSquaredTravel(two, one), std::invalid_argument);
  std::vector<Eigen::Vector3d> bad = two;
  bad[1].y() = std::nan("");
  try {
    assignSlotsMinSquaredTravel(bad, two);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("drones[1]"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(assignSlotsMinSquaredTravel({}, two).empty());
}
