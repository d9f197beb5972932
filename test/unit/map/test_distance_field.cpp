#include "pf_tracker/core/map/distance_field.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <limits>
#include <random>
#include <set>

using pf_tracker::DistanceField;

namespace {

std::vector<Eigen::Vector3i> randomCells(std::mt19937& rng, const Eigen::Vector3i& size, int n) {
  std::vector<Eigen::Vector3i> cells;
  for (int i = 0; i < n; ++i) {
    cells.emplace_back(std::uniform_int_distribution<int>(0, size.x() - 1)(rng),
                       std::uniform_int_distribution<int>(0, size.y() - 1)(rng),
                       std::uniform_int_distribution<int>(0, size.z() - 1)(rng));
  }
  return cells;
}

int bruteForceD2(const std::vector<Eigen::Vector3i>& occupied, const Eigen::Vector3i& c) {
  int best = std::numeric_limits<int>::max();
  for (const auto& o : occupied) best = std::min(best, (o - c).squaredNorm());
  return best;
}

}  // namespace

TEST(DistanceField, ExactAgainstBruteForceOnEveryCell) {
  std::mt19937 rng(7);
  const Eigen::Vector3i size(23, 17, 11);
  const auto occupied = randomCells(rng, size, 40);
  DistanceField f;
  f.build(Eigen::Vector3d(-1.0, 2.0, 0.5), 0.1, size, occupied);
  int checked = 0;
  for (int z = 0; z < size.z(); ++z)
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x) {
        const Eigen::Vector3i c(x, y, z);
        const int32_t s = f.siteOf(f.index(c));
        ASSERT_NE(s, DistanceField::kNone);
        ASSERT_TRUE(f.isOccupied(s));
        ASSERT_EQ((f.coords(s) - c).squaredNorm(), bruteForceD2(occupied, c)) << c.transpose();
        ++checked;
      }
  EXPECT_EQ(checked, size.prod());
}

TEST(DistanceField, EmptyGridHasNoSites) {
  DistanceField f;
  f.build(Eigen::Vector3d::Zero(), 0.2, Eigen::Vector3i(4, 4, 4), {});
  EXPECT_FALSE(f.hasObstacles());
  EXPECT_EQ(f.siteAt(Eigen::Vector3d(0.3, 0.3, 0.3)), DistanceField::kNone);
  EXPECT_EQ(f.siteAt(Eigen::Vector3d(30.0, 0.3, 0.3)), DistanceField::kNone);
}

TEST(DistanceField, RejectsBadGrid) {
  DistanceField f;
  EXPECT_THROW(f.build(Eigen::Vector3d::Zero(), 0.0, Eigen::Vector3i(4, 4, 4), {}), std::invalid_argument);
  EXPECT_THROW(f.build(Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3i(0, 4, 4), {}), std::invalid_argument);
  EXPECT_THROW(f.build(Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3i(4, 4, 4), {Eigen::Vector3i(4, 0, 0)}),
               std::invalid_argument);
}

TEST(DistanceField, IncrementalInsertMatchesRebuildWithinRange) {
  std::mt19937 rng(11);
  const Eigen::Vector3i size(30, 24, 16);
  auto occupied = randomCells(rng, size, 25);
  DistanceField inc;
  inc.build(Eigen::Vector3d::Zero(), 0.1, size, occupied);
  const auto added = randomCells(rng, size, 15);
  inc.insertOccupied(added, 1.0);  // 10 cells
  occupied.insert(occupied.end(), added.begin(), added.end());
  int mismatches = 0, checked = 0;
  for (int z = 0; z < size.z(); ++z)
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x) {
        const Eigen::Vector3i c(x, y, z);
        const int truth = bruteForceD2(occupied, c);
        if (truth > 100) continue;  // beyond the propagation range
        ++checked;
        const int got = (inc.coords(inc.siteOf(inc.index(c))) - c).squaredNorm();
        if (got != truth) ++mismatches;
        // Vector propagation may pick a marginally farther site, never by more than a cell.
        EXPECT_LE(std::sqrt(got) - std::sqrt(truth), 1.0) << c.transpose();
      }
  EXPECT_GT(checked, 1000);
  EXPECT_LE(mismatches, checked / 100) << mismatches << " of " << checked;
}

TEST(DistanceField, ComponentsSeparateBlobsAndJoinDiagonalNeighbours) {
  const std::vector<Eigen::Vector3i> cells = {{1, 1, 1}, {2, 2, 2}, {3, 3, 2},   // diagonal chain
                                              {8, 1, 1}, {8, 2, 1}, {8, 3, 1}};  // a separate bar
  DistanceField f;
  f.build(Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3i(10, 6, 4), cells);
  const auto comp = [&](int i) { return f.component(f.index(cells[i])); };
  EXPECT_EQ(comp(0), comp(1));
  EXPECT_EQ(comp(1), comp(2));
  EXPECT_EQ(comp(3), comp(4));
  EXPECT_EQ(comp(4), comp(5));
  EXPECT_NE(comp(0), comp(3));
  EXPECT_EQ(f.component(f.index(Eigen::Vector3i(5, 5, 3))), DistanceField::kNone);  // free cell
  // An inserted cell touching the bar joins it; an isolated one gets a new label.
  f.insertOccupied({Eigen::Vector3i(9, 4, 1), Eigen::Vector3i(5, 5, 3)}, 1.0);
  EXPECT_EQ(f.component(f.index(Eigen::Vector3i(9, 4, 1))), comp(3));
  const int32_t lone = f.component(f.index(Eigen::Vector3i(5, 5, 3)));
  EXPECT_NE(lone, comp(0));
  EXPECT_NE(lone, comp(3));
  EXPECT_NE(lone, DistanceField::kNone);
}

TEST(DistanceField, OctreeVoxelsBecomeCellsIncludingPrunedLeaves) {
  octomap::OcTree tree(0.1);
  // A 0.8 m cube aligned with the octree (prunes to one 8x8x8 leaf) and one single voxel.
  for (double x = 0.05; x < 0.8; x += 0.1)
    for (double y = 0.05; y < 0.8; y += 0.1)
      for (double z = 0.05; z < 0.8; z += 0.1) tree.updateNode(octomap::point3d(x, y, z), true);
  tree.updateNode(octomap::point3d(2.05, -1.05, 0.35), true);
  tree.updateInnerOccupancy();
  tree.prune();
  ASSERT_LT(tree.getNumLeafNodes(), 100u);  // pruned
  DistanceField f;
  f.buildFromOctree(tree, 0.5);
  EXPECT_EQ(f.occupiedCount(), 512u + 1u);
  std::set<std::tuple<long, long, long>> centers;
  for (const int32_t c : f.occupiedCells()) {
    const Eigen::Vector3d p = f.cellCenter(c);
    const octomap::OcTreeNode* n = tree.search(p.x(), p.y(), p.z());
    ASSERT_NE(n, nullptr) << p.transpose();
    EXPECT_TRUE(tree.isNodeOccupied(n));
    centers.emplace(std::lround(p.x() * 100), std::lround(p.y() * 100), std::lround(p.z() * 100));
  }
  EXPECT_TRUE(centers.count({205, -105, 35}));
  // The padding: a point 0.45 m beyond the box is still inside the grid, 0.6 m is not.
  EXPECT_NE(f.cellAt(Eigen::Vector3d(2.54, -1.05, 0.35)), DistanceField::kNone);
  EXPECT_EQ(f.cellAt(Eigen::Vector3d(2.71, -1.05, 0.35)), DistanceField::kNone);
}

TEST(DistanceField, NearestOccupiedIsTheNearestCubeAtRandomPoints) {
  std::mt19937 rng(3);
  const Eigen::Vector3i size(20, 20, 12);
  const auto occupied = randomCells(rng, size, 30);
  DistanceField f;
  const double res = 0.1;
  f.build(Eigen::Vector3d(0.3, -0.2, 0.0), res, size, occupied);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int exact = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = f.origin() + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(size.cast<double>()) * res;
    double d = 0.0;
    ASSERT_NE(f.nearestOccupied(p, &d), DistanceField::kNone);
    double truth = std::numeric_limits<double>::infinity();
    for (const auto& c : occupied) truth = std::min(truth, (f.closestPointOnCell(f.index(c), p) - p).norm());
    EXPECT_GE(d, truth - 1e-12);
    EXPECT_LE(d - truth, 0.37 * res) << p.transpose();
    if (d - truth < 1e-9) ++exact;
  }
  EXPECT_GT(exact, n * 95 / 100);
}
