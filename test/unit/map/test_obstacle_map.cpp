#include "pf_tracker/core/map/map_builder.hpp"
#include "pf_tracker/core/map/obstacle_map.hpp"

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <random>

using namespace pf_tracker;

namespace {

const std::string kGeb079 = PF_SOURCE_DIR "/../shared/data/geb079.bt";

bool fileExists(const std::string& f) { return std::ifstream(f).good(); }

Eigen::Isometry3d at(double x, double y, double z, double yaw = 0.0) {
  return poseFromXyzRpy({x, y, z}, {0.0, 0.0, yaw});
}

// FCL's own distance from a sphere to the occupied voxels of a tree placed at T_W_M.
double fclOctreeDistance(const std::shared_ptr<const octomap::OcTree>& tree, const Eigen::Isometry3d& T_W_M,
                         const Eigen::Vector3d& p_W, double radius) {
  fcl::CollisionObjectd map(std::make_shared<fcl::OcTreed>(tree), T_W_M);
  fcl::CollisionObjectd ball(std::make_shared<fcl::Sphered>(radius), Eigen::Isometry3d(Eigen::Translation3d(p_W)));
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  fcl::distance(&map, &ball, req, res);
  return res.min_distance;
}

// Brute force over every occupied leaf cube of the tree (map frame).
double bruteForceDistance(const octomap::OcTree& tree, const Eigen::Vector3d& p_M) {
  double best = std::numeric_limits<double>::infinity();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double h = 0.5 * it.getSize();
    const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
    const Eigen::Vector3d q = p_M.cwiseMax(c - Eigen::Vector3d::Constant(h)).cwiseMin(c + Eigen::Vector3d::Constant(h));
    best = std::min(best, (q - p_M).norm());
  }
  return best;
}

// Random points whose octree cell is known free, with at least min_clear to the nearest voxel.
std::vector<Eigen::Vector3d> randomFreePoints(const ObstacleMap& map, const octomap::OcTree& tree, int n,
                                              unsigned seed, double min_clear_m = 0.1) {
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(z0, z1);
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < n) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    const octomap::OcTreeNode* node = tree.search(p.x(), p.y(), p.z());
    if (!node || tree.isNodeOccupied(node)) continue;
    ObstacleInfo o;
    if (!map.nearestVoxel(p, &o) || o.clearance_m < min_clear_m) continue;
    out.push_back(p);
  }
  return out;
}

std::shared_ptr<octomap::OcTree> twoWalls() {
  MapBuilderSpec spec;
  spec.resolution_m = 0.1;
  spec.solids.push_back(wallSolid({-2.0, 1.0}, {2.0, 1.0}, 2.5, 0.2));
  spec.solids.push_back(wallSolid({-2.0, -1.0}, {2.0, -1.0}, 2.5, 0.2));
  return buildOctree(spec);
}

}  // namespace

class Geb079 : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fileExists(kGeb079)) GTEST_SKIP() << "shared data " << kGeb079 << " absent: real-map tests skipped";
    tree_ = readOctomapFile(kGeb079);
  }
  std::shared_ptr<octomap::OcTree> tree_;
};

TEST_F(Geb079, AgreesWithFclAndBruteForceAtRandomFreePoints) {
  ObstacleMap map;
  map.addOctree(tree_, "geb079", Eigen::Isometry3d::Identity());
  const double res = tree_->getResolution();
  const double radius = 0.05;
  const auto points = randomFreePoints(map, *tree_, 80, 42);
  double worst_fcl = 0.0, worst_brute = 0.0;
  for (const auto& p : points) {
    ObstacleInfo o;
    ASSERT_TRUE(map.nearestVoxel(p, &o));
    const double brute = bruteForceDistance(*tree_, p);
    const double fcl = fclOctreeDistance(tree_, Eigen::Isometry3d::Identity(), p, radius);
    worst_brute = std::max(worst_brute, std::abs(o.clearance_m - brute));
    worst_fcl = std::max(worst_fcl, std::abs(o.clearance_m - radius - fcl));
    EXPECT_NEAR(o.clearance_m, brute, 0.5 * res) << p.transpose();
    EXPECT_NEAR(o.clearance_m - radius, fcl, 0.5 * res) << p.transpose();
    // The full query's nearest obstacle is the same contact; its normal points from it to the drone.
    const auto q = map.query(Eigen::Isometry3d(Eigen::Translation3d(p)), Shape::sphere(radius), 3.0);
    ASSERT_FALSE(q.empty());
    EXPECT_NEAR(q.front().clearance_m, o.clearance_m - radius, 1e-9);
    EXPECT_NEAR(q.front().normal_W.norm(), 1.0, 1e-9);
    EXPECT_NEAR((p - q.front().nearest_point_W).normalized().dot(q.front().normal_W), 1.0, 1e-6);
    for (const auto& ob : q) EXPECT_LE(ob.clearance_m, 3.0);
  }
  RecordProperty("worst_abs_error_vs_fcl_m", std::to_string(worst_fcl));
  RecordProperty("worst_abs_error_vs_brute_force_m", std::to_string(worst_brute));
}

TEST_F(Geb079, PoseOffsetMovesTheMapExactly) {
  const Eigen::Isometry3d T_W_M = poseFromXyzRpy({5.0, -3.0, 1.0}, {0.0, 0.0, 0.7});
  ObstacleMap plain, moved;
  plain.addOctree(tree_, "a", Eigen::Isometry3d::Identity());
  moved.addOctree(tree_, "a", T_W_M);
  const auto points = randomFreePoints(plain, *tree_, 30, 5, 0.25);
  for (const auto& p_M : points) {
    const Eigen::Vector3d p_W = T_W_M * p_M;
    const auto a = plain.query(Eigen::Isometry3d(Eigen::Translation3d(p_M)), Shape::sphere(0.2), 1.0);
    const auto b = moved.query(Eigen::Isometry3d(Eigen::Translation3d(p_W)), Shape::sphere(0.2), 1.0);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a[i].clearance_m, b[i].clearance_m, 1e-9);
      EXPECT_TRUE((T_W_M.linear() * a[i].normal_W).isApprox(b[i].normal_W, 1e-9));
      EXPECT_TRUE((T_W_M * a[i].nearest_point_W).isApprox(b[i].nearest_point_W, 1e-9));
    }
    if (!b.empty()) {
      const double fcl = fclOctreeDistance(tree_, T_W_M, p_W, 0.2);
      EXPECT_NEAR(b.front().clearance_m, fcl, 0.5 * tree_->getResolution()) << p_W.transpose();
    }
  }
}

TEST_F(Geb079, VoxelsInsertedIntoTheFieldAgreeWithBruteForce) {
  auto tree = std::make_shared<octomap::OcTree>(*tree_);  // a copy: insertion also updates the tree
  ObstacleMap map;
  map.addOctree(tree, "geb079", Eigen::Isometry3d::Identity());
  const double res = tree->getResolution();
  const auto centres = randomFreePoints(map, *tree, 4, 77, 0.5);
  for (const auto& c : centres) {  // a 0.4 m box of voxels at each centre
    std::vector<Eigen::Vector3d> box;
    for (double dx = -0.2 + 0.5 * res; dx < 0.2; dx += res)
      for (double dy = -0.2 + 0.5 * res; dy < 0.2; dy += res)
        for (double dz = -0.2 + 0.5 * res; dz < 0.2; dz += res) box.push_back(c + Eigen::Vector3d(dx, dy, dz));
    ASSERT_EQ(map.insertPointCloud(box), 0u);
  }
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  int checked = 0;
  for (const auto& c : centres) {
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d p = c + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const octomap::OcTreeNode* n = tree->search(p.x(), p.y(), p.z());
      if (n && tree->isNodeOccupied(n)) continue;
      ObstacleInfo o;
      ASSERT_TRUE(map.nearestVoxel(p, &o));
      EXPECT_NEAR(o.clearance_m, bruteForceDistance(*tree, p), 0.5 * res) << p.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 80);
}

TEST(ObstacleMap, PrimitiveDistancesAreAnalytic) {
  ObstacleMap map;
  map.addPrimitive({"ball", Shape::sphere(0.5), at(3.0, 0.0, 1.0), Eigen::Vector3d::Zero()});
  map.addPrimitive({"crate", Shape::box(1.0, 2.0, 1.0), at(0.0, 5.0, 0.5), Eigen::Vector3d::Zero()});
  map.addPrimitive({"pole", Shape::cylinder(0.2, 3.0), at(-4.0, 0.0, 1.5), Eigen::Vector3d::Zero()});
  const Shape hull = Shape::sphere(0.25);
  auto only = [&](const Eigen::Vector3d& p, const std::string& id) {
    for (const auto& o : map.query(Eigen::Isometry3d(Eigen::Translation3d(p)), hull, 10.0))
      if (o.id == id) return o;
    ADD_FAILURE() << id << " not reported";
    return ObstacleInfo();
  };
  // Sphere: centre distance 2.0 - radius 0.5 - hull 0.25.
  auto o = only({1.0, 0.0, 1.0}, "ball");
  EXPECT_NEAR(o.clearance_m, 1.25, 1e-12);
  EXPECT_TRUE(o.normal_W.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
  EXPECT_TRUE(o.nearest_point_W.isApprox(Eigen::Vector3d(2.5, 0, 1.0), 1e-12));
  // Box face (y = 4.0), edge and corner.
  o = only({0.2, 3.0, 0.5}, "crate");
  EXPECT_NEAR(o.clearance_m, 1.0 - 0.25, 1e-12);
  EXPECT_TRUE(o.normal_W.isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  o = only({1.5, 3.0, 0.5}, "crate");  // edge at (0.5, 4.0)
  EXPECT_NEAR(o.clearance_m, std::hypot(1.0, 1.0) - 0.25, 1e-12);
  o = only({1.5, 3.0, 2.0}, "crate");  // corner at (0.5, 4.0, 1.0)
  EXPECT_NEAR(o.clearance_m, std::sqrt(3.0) - 0.25, 1e-12);
  EXPECT_TRUE(o.nearest_point_W.isApprox(Eigen::Vector3d(0.5, 4.0, 1.0), 1e-12));
  // Cylinder side, cap and rim.
  o = only({-3.0, 0.0, 1.0}, "pole");
  EXPECT_NEAR(o.clearance_m, 0.8 - 0.25, 1e-12);
  o = only({-4.0, 0.1, 4.0}, "pole");
  EXPECT_NEAR(o.clearance_m, 1.0 - 0.25, 1e-12);
  EXPECT_TRUE(o.normal_W.isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  o = only({-3.2, 0.0, 3.6}, "pole");  // rim at (-3.8, 0, 3.0): (0.6, 0.6)
  EXPECT_NEAR(o.clearance_m, std::hypot(0.6, 0.6) - 0.25, 1e-12);
}

TEST(ObstacleMap, PrimitiveDistancesMatchFclForRotatedShapesAndNonSphereHulls) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3.0, 3.0), a(-3.14, 3.14);
  const std::vector<Shape> shapes = {Shape::box(1.0, 0.4, 0.7), Shape::cylinder(0.3, 1.2), Shape::sphere(0.4)};
  const std::vector<Shape> hulls = {Shape::sphere(0.3), Shape::cylinder(0.3, 0.15), Shape::box(0.5, 0.5, 0.15)};
  for (int trial = 0; trial < 60; ++trial) {
    const Shape& s = shapes[trial % 3];
    const Shape& hull = hulls[(trial / 3) % 3];
    const Eigen::Isometry3d T_O = poseFromXyzRpy({0, 0, 0}, {a(rng), a(rng), a(rng)});
    const Eigen::Isometry3d T_D = poseFromXyzRpy({u(rng), u(rng), u(rng)}, {0.0, 0.0, a(rng)});
    ObstacleMap map;
    map.addPrimitive({"p", s, T_O, Eigen::Vector3d::Zero()});
    const auto q = map.query(T_D, hull, 100.0);
    ASSERT_EQ(q.size(), 1u);
    fcl::CollisionObjectd oa(hull.type == Shape::Type::Sphere
                                 ? std::shared_ptr<fcl::CollisionGeometryd>(std::make_shared<fcl::Sphered>(hull.size.x()))
                             : hull.type == Shape::Type::Box
                                 ? std::shared_ptr<fcl::CollisionGeometryd>(
                                       std::make_shared<fcl::Boxd>(hull.size.x(), hull.size.y(), hull.size.z()))
                                 : std::make_shared<fcl::Cylinderd>(hull.size.x(), hull.size.y()),
                             T_D);
    std::shared_ptr<fcl::CollisionGeometryd> g;
    if (s.type == Shape::Type::Box) g = std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    if (s.type == Shape::Type::Cylinder) g = std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y());
    if (s.type == Shape::Type::Sphere) g = std::make_shared<fcl::Sphered>(s.size.x());
    fcl::CollisionObjectd ob(g, T_O);
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    fcl::distance(&oa, &ob, req, res);
    if (res.min_distance <= 0.0) continue;  // penetration: FCL reports -1
    EXPECT_NEAR(q[0].clearance_m, res.min_distance, 2e-3) << "trial " << trial;
    EXPECT_NEAR(q[0].normal_W.norm(), 1.0, 1e-9);
  }
}

TEST(ObstacleMap, MovingObstacleVelocityIsReportedAndTheDroneIgnoresItself) {
  ObstacleMap map;
  map.addPrimitive({"cart", Shape::box(0.5, 0.5, 1.0), at(2.0, 0.0, 0.5), Eigen::Vector3d(-0.4, 0.1, 0.0)});
  map.setBody({"drone1", Shape::sphere(0.3), at(0.0, 0.0, 1.0), Eigen::Vector3d(1.0, 0.0, 0.0)});
  map.setBody({"drone2", Shape::sphere(0.3), at(0.0, 1.5, 1.0), Eigen::Vector3d(0.0, -0.7, 0.2)});
  const auto q = map.query(at(0.0, 0.0, 1.0), Shape::sphere(0.3), 3.0, "drone1");
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].id, "body:drone2");  // clearance 0.9 < 1.45
  EXPECT_EQ(q[0].source, ObstacleInfo::Source::Body);
  EXPECT_NEAR(q[0].clearance_m, 0.9, 1e-12);
  EXPECT_TRUE(q[0].velocity_W.isApprox(Eigen::Vector3d(0.0, -0.7, 0.2)));
  EXPECT_EQ(q[1].id, "cart");
  EXPECT_TRUE(q[1].velocity_W.isApprox(Eigen::Vector3d(-0.4, 0.1, 0.0)));
  // The body moves; the next query sees it where it is now.
  map.setBody({"drone2", Shape::sphere(0.3), at(0.0, 3.0, 1.0), Eigen::Vector3d::Zero()});
  EXPECT_EQ(map.query(at(0.0, 0.0, 1.0), Shape::sphere(0.3), 3.0, "drone1").front().id, "cart");
  EXPECT_THROW(map.setBody({"bad", Shape::sphere(0.3), at(std::nan(""), 0, 0), Eigen::Vector3d::Zero()}),
               std::invalid_argument);
}

TEST(ObstacleMap, TwoWallsAreTwoObstaclesAndOneWallIsOne) {
  ObstacleMap map;
  map.addOctree(twoWalls(), "corridor", Eigen::Isometry3d::Identity());
  const Shape hull = Shape::sphere(0.2);
  // Between the walls (inner faces at y = +-0.9, give or take the voxelisation).
  auto q = map.query(at(0.05, 0.25, 1.25), hull, 1.5);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_NE(q[0].id, q[1].id);
  EXPECT_NEAR(q[0].normal_W.y(), -1.0, 0.05);  // nearer wall at y = +0.9: pushes toward -y
  EXPECT_NEAR(q[1].normal_W.y(), 1.0, 0.05);
  EXPECT_NEAR(q[0].clearance_m, 0.9 - 0.25 - 0.2, 0.06);
  EXPECT_NEAR(q[1].clearance_m, 0.9 + 0.25 - 0.2, 0.06);
  // Close to one wall with the other out of range: one obstacle, not one per voxel.
  q = map.query(at(0.3, 0.5, 1.0), hull, 0.6);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_NEAR(q[0].normal_W.y(), -1.0, 0.05);
}

TEST(ObstacleMap, WallAndFloorOfOneConnectedPieceAreTwoObstacles) {
  MapBuilderSpec spec;
  spec.resolution_m = 0.1;
  spec.solids.push_back(wallSolid({-2.0, 1.0}, {2.0, 1.0}, 2.5, 0.2));
  spec.solids.push_back({Shape::box(4.0, 4.0, 0.2), at(0.0, -1.0, -0.1)});  // floor touching the wall
  ObstacleMap map;
  map.addOctree(buildOctree(spec), "room", Eigen::Isometry3d::Identity());
  const auto q = map.query(at(0.05, 0.35, 0.55), Shape::sphere(0.2), 1.0);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[1].id.rfind(q[0].id + ":", 0), 0u) << q[1].id;  // one component ...
  EXPECT_NE(q[0].id, q[1].id);                                // ... two obstacles
  EXPECT_NEAR(std::abs(q[0].normal_W.dot(q[1].normal_W)), 0.0, 0.1);
}

TEST(ObstacleMap, AddMoveRemovePrimitives) {
  ObstacleMap map;
  const Eigen::Isometry3d drone = at(0.0, 0.0, 1.0);
  const Shape hull = Shape::sphere(0.3);
  EXPECT_TRUE(map.query(drone, hull, 2.0).empty());
  map.addPrimitive({"box", Shape::box(0.4, 0.4, 0.4), at(1.5, 0.0, 1.0), Eigen::Vector3d::Zero()});
  auto q = map.query(drone, hull, 2.0);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_NEAR(q[0].clearance_m, 1.5 - 0.2 - 0.3, 1e-12);
  EXPECT_THROW(map.addPrimitive({"box", Shape::sphere(1.0), at(0, 0, 0), Eigen::Vector3d::Zero()}),
               std::invalid_argument);
  map.movePrimitive("box", at(0.0, -1.0, 1.0), Eigen::Vector3d(0.0, 0.5, 0.0));
  q = map.query(drone, hull, 2.0);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_NEAR(q[0].clearance_m, 1.0 - 0.2 - 0.3, 1e-12);
  EXPECT_TRUE(q[0].normal_W.isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_THROW(map.movePrimitive("nothing", at(0, 0, 0), Eigen::Vector3d::Zero()), std::out_of_range);
  EXPECT_THROW(map.movePrimitive("box", at(0, 0, 0), Eigen::Vector3d(std::nan(""), 0, 0)), std::invalid_argument);
  EXPECT_TRUE(map.removePrimitive("box"));
  EXPECT_FALSE(map.removePrimitive("box"));
  EXPECT_TRUE(map.query(drone, hull, 2.0).empty());
}

TEST(ObstacleMap, PointCloudInsertionUpdatesTheField) {
  ObstacleMap map;
  map.addEmptyLayer("cloud", at(1.0, 0.0, 0.0, 0.3), Eigen::Vector3d(-2, -2, 0), Eigen::Vector3d(2, 2, 2), 0.1);
  EXPECT_TRUE(map.query(at(1.0, 0.0, 1.0), Shape::sphere(0.2), 1.5).empty());
  std::vector<Eigen::Vector3d> pts;
  for (double z = 0.05; z < 2.0; z += 0.05) pts.emplace_back(2.0, 0.0, z);  // a pole 1 m away
  pts.emplace_back(50.0, 0.0, 1.0);                                       // outside every layer
  EXPECT_EQ(map.insertPointCloud(pts), 1u);
  const auto q = map.query(at(1.0, 0.0, 1.0), Shape::sphere(0.2), 1.5);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_NEAR(q[0].clearance_m, 1.0 - 0.2, 0.1);
  EXPECT_NEAR(q[0].normal_W.x(), -1.0, 0.1);
}

TEST(ObstacleMap, QueryHonoursInfluenceRadiusMaxObstaclesAndRejectsBadInput) {
  MapQueryConfig cfg;
  cfg.max_obstacles = 2;
  ObstacleMap map(cfg);
  for (int i = 0; i < 5; ++i) {
    map.addPrimitive({"b" + std::to_string(i), Shape::sphere(0.1), at(1.0 + i, 0, 0), Eigen::Vector3d::Zero()});
  }
  auto q = map.query(at(0, 0, 0), Shape::sphere(0.1), 10.0);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].id, "b0");
  EXPECT_EQ(q[1].id, "b1");
  q = map.query(at(0, 0, 0), Shape::sphere(0.1), 0.7);
  ASSERT_EQ(q.size(), 0u);  // b0 is 0.8 m away
  EXPECT_THROW(map.query(at(std::nan(""), 0, 0), Shape::sphere(0.1), 1.0), std::invalid_argument);
  EXPECT_THROW(map.query(at(0, 0, 0), Shape::sphere(-0.1), 1.0), std::invalid_argument);
  EXPECT_THROW(map.query(at(0, 0, 0), Shape::sphere(0.1), -1.0), std::invalid_argument);
}

TEST(ObstacleMap, MissingOrBadMapFileIsAnErrorNamingTheFile) {
  ObstacleMap map;
  try {
    map.loadOctomap("/nonexistent/dir/lab.bt", "lab", Eigen::Isometry3d::Identity());
    FAIL() << "missing file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/lab.bt"), std::string::npos) << e.what();
  }
  const std::string junk = testing::TempDir() + "junk_map.bt";
  std::ofstream(junk) << "this is not an octree";
  try {
    map.loadOctomap(junk, "junk", Eigen::Isometry3d::Identity());
    FAIL() << "junk file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(junk), std::string::npos) << e.what();
  }
  EXPECT_TRUE(map.layers().empty());
  // Through the YAML config: the octomap named in the config is the one reported.
  const auto cfg = parseMapConfig("octomaps:\n  - file: missing_room.bt\n", "/tmp/nowhere");
  try {
    ObstacleMap::fromConfig(cfg);
    FAIL() << "missing map in config accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/nowhere/missing_room.bt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadMapConfig("/nonexistent/map.yaml"), std::runtime_error);
}

TEST(MapConfig, ParsesOctomapsPosesPrimitivesAndNamesBadFields) {
  const auto cfg = parseMapConfig(R"(
octomaps:
  - file: lab.bt
    pose: {xyz: [1, 2, 0], rpy: [0, 0, 1.5707963267948966]}
  - file: /abs/other.ot
    name: annex
primitives:
  - id: table
    shape: box
    dimensions: [1.2, 0.8, 0.75]
    pose: {xyz: [2, 1, 0.375]}
  - id: person
    shape: cylinder
    dimensions: [0.25, 1.8]
    velocity: [0.5, 0, 0]
query: {max_range_m: 1.5, separation_angle_deg: 40, max_obstacles: 4}
)",
                                  "/maps");
  ASSERT_EQ(cfg.octomaps.size(), 2u);
  EXPECT_EQ(cfg.octomaps[0].file, "/maps/lab.bt");
  EXPECT_EQ(cfg.octomaps[0].name, "lab");
  EXPECT_TRUE((cfg.octomaps[0].T_W_M * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(1, 3, 0), 1e-12));
  EXPECT_EQ(cfg.octomaps[1].file, "/abs/other.ot");
  EXPECT_EQ(cfg.octomaps[1].name, "annex");
  ASSERT_EQ(cfg.primitives.size(), 2u);
  EXPECT_EQ(cfg.primitives[1].shape.type, Shape::Type::Cylinder);
  EXPECT_DOUBLE_EQ(cfg.primitives[1].velocity_W.x(), 0.5);
  EXPECT_DOUBLE_EQ(cfg.query.max_range_m, 1.5);
  EXPECT_EQ(cfg.query.max_obstacles, 4);
  auto expectError = [](const std::string& yaml, const std::string& field) {
    try {
      parseMapConfig(yaml, "");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expectError("primitives:\n  - {id: a, shape: cone, dimensions: [1]}\n", "primitives[0].shape");
  expectError("primitives:\n  - {id: a, shape: box, dimensions: [1, 2]}\n", "primitives[0].shape");
  expectError("primitives:\n  - {id: a, shape: sphere, dimensions: [-1]}\n", "radius");
  expectError("primitives:\n  - {id: a, shape: sphere, dimensions: [1], pose: {xyz: [0, .nan, 0]}}\n",
              "primitives[0].pose.xyz[1]");
  expectError("query: {max_range_m: 0}\n", "query.max_range_m");
  expectError("octomaps: [ {file: a.bt, pose: {xyz: [1, 2]}} ]\n", "octomaps[0].pose.xyz");
  expectError("octomaps: [ {file: a.bt\n", "YAML");
}

TEST(MapBuilder, WritesAReadableMapWithTheSolids) {
  const auto spec = parseMapBuilderSpec(R"(
resolution: 0.1
solids:
  - {type: wall, from: [0, 0], to: [4, 0], height: 2.0, thickness: 0.2}
  - {type: box, size: [0.6, 0.6, 0.6], pose: {xyz: [2, 2, 0.3]}}
  - {type: cylinder, radius: 0.3, height: 1.0, pose: {xyz: [-2, 2, 0.5]}}
  - {type: sphere, radius: 0.3, pose: {xyz: [0, 3, 1.0]}}
)");
  auto tree = buildOctree(spec);
  const std::string file = testing::TempDir() + "builder_test.bt";
  writeOctomapBinary(*tree, file);
  const auto back = readOctomapFile(file);
  auto occupied = [&](double x, double y, double z) {
    const auto* n = back->search(x, y, z);
    return n && back->isNodeOccupied(n);
  };
  EXPECT_TRUE(occupied(1.0, 0.05, 1.0));    // wall
  EXPECT_FALSE(occupied(1.0, 0.25, 1.0));   // beside the wall
  EXPECT_FALSE(occupied(1.0, 0.05, 2.15));  // above it
  EXPECT_TRUE(occupied(2.05, 2.05, 0.35));  // box
  EXPECT_TRUE(occupied(-2.05, 2.05, 0.5));  // cylinder
  EXPECT_FALSE(occupied(-2.35, 2.35, 0.5)); // outside its round side
  EXPECT_TRUE(occupied(0.05, 3.05, 1.05));  // sphere
  // Distances on the built map match the solids within the voxelisation.
  ObstacleMap map;
  map.addOctree(back, "built", Eigen::Isometry3d::Identity());
  ObstacleInfo o;
  ASSERT_TRUE(map.nearestVoxel(Eigen::Vector3d(1.0, -1.0, 1.0), &o));
  EXPECT_NEAR(o.clearance_m, 0.9, 0.1);
  EXPECT_THROW(parseMapBuilderSpec("solids:\n  - {type: wall, from: [0, 0], to: [0, 0], height: 1, thickness: 0.1}\n"),
               std::invalid_argument);
  EXPECT_THROW(parseMapBuilderSpec("solids:\n  - {type: pyramid}\n"), std::invalid_argument);
  std::remove(file.c_str());
}

TEST(ObstacleMap, CylinderHullAgainstAWallMatchesFcl) {
  auto tree = twoWalls();
  ObstacleMap map;
  map.addOctree(tree, "corridor", Eigen::Isometry3d::Identity());
  const Shape hull = Shape::cylinder(0.3, 0.15);
  for (const double y : {-0.4, -0.1, 0.2, 0.5}) {
    const Eigen::Isometry3d T = at(0.3, y, 1.2, 0.4);
    const auto q = map.query(T, hull, 1.5);
    ASSERT_EQ(q.size(), 2u) << y;
    fcl::CollisionObjectd walls(std::make_shared<fcl::OcTreed>(std::shared_ptr<const octomap::OcTree>(tree)),
                                Eigen::Isometry3d::Identity());
    fcl::CollisionObjectd body(std::make_shared<fcl::Cylinderd>(0.3, 0.15), T);
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    fcl::distance(&walls, &body, req, res);
    EXPECT_NEAR(q.front().clearance_m, res.min_distance, 0.5 * tree->getResolution()) << y;
  }
}

TEST(ObstacleMap, PointCloudIntoALoadedMapAddsANewObstacle) {
  ObstacleMap map;
  map.addOctree(twoWalls(), "corridor", Eigen::Isometry3d::Identity());
  const Eigen::Isometry3d drone = at(0.0, 0.0, 1.2);
  const auto before = map.query(drone, Shape::sphere(0.2), 1.5);
  std::vector<Eigen::Vector3d> pole;
  for (double z = 0.05; z < 2.5; z += 0.1) pole.emplace_back(0.65, 0.05, z);
  EXPECT_EQ(map.insertPointCloud(pole), 0u);
  const auto after = map.query(drone, Shape::sphere(0.2), 1.5);
  ASSERT_FALSE(after.empty());
  EXPECT_NEAR(after.front().clearance_m, 0.6 - 0.2, 0.06);  // the pole's voxels start at x = 0.6
  EXPECT_NEAR(after.front().normal_W.x(), -1.0, 0.15);
  EXPECT_LT(after.front().clearance_m, before.front().clearance_m);
  EXPECT_EQ(after.size(), before.size() + 1) << "the pole is a new, separate obstacle";
}

// Found by test/fuzz (fuzz_yaml_loaders): a map config whose root or entries are scalars made yaml-cpp
// throw its own exception ("operator[] call on a scalar") instead of a clear std::invalid_argument.
TEST(MapConfig, ScalarsWhereMappingsBelongAreClearErrors) {
  for (const char* text : {"just some text", "[1, 2, 3]", "octomaps: [a, b]", "primitives: [3]",
                           "octomaps: [{file: a.bt, pose: 5}]"}) {
    try {
      parseMapConfig(text, "/tmp");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      const std::string why = e.what();
      EXPECT_TRUE(why.find("map config") != std::string::npos || why.find("octomaps[0]") != std::string::npos ||
                  why.find("primitives[0]") != std::string::npos)
          << "the message names what was wrong: " << text << ": " << why;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not an invalid_argument for '" << text << "': " << e.what();
    }
  }
}

// The add/move services refuse what no lab would mean: a 10^9 m box, an obstacle placed on a drone.
TEST(ObstacleMapPlausibility, HugeObstaclesAndObstaclesOnADroneAreRefusedWithTheReason) {
  PrimitiveObstacle huge;
  huge.id = "huge";
  huge.shape = Shape::box(1e9, 1e9, 1e9);
  const std::map<std::string, Eigen::Vector3d> drones = {{"drone1", Eigen::Vector3d(0, 0, 1)},
                                                         {"drone2", Eigen::Vector3d(5, 0, 1)}};
  try {
    checkPrimitivePlausible(huge, drones, 0.3, 30.0);
    FAIL() << "a 10^9 m box was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than the map allows"), std::string::npos) << e.what();
  }
  PrimitiveObstacle on_drone;
  on_drone.id = "pillar";
  on_drone.shape = Shape::cylinder(0.2, 2.0);
  on_drone.T_W_O.translation() = Eigen::Vector3d(5.3, 0.0, 1.0);  // 0.3 m from drone2: hull touches it
  try {
    checkPrimitivePlausible(on_drone, drones, 0.3, 30.0);
    FAIL() << "an obstacle on drone2 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("would contain drone 'drone2'"), std::string::npos) << e.what();
  }
  on_drone.T_W_O.translation() = Eigen::Vector3d(2.5, 0.0, 1.0);  // clear of both
  EXPECT_NO_THROW(checkPrimitivePlausible(on_drone, drones, 0.3, 30.0));
}
