#include "pf_tracker/core/control/controller_geofence.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace pf_tracker;

namespace {
GeofenceConfig box() {
  GeofenceConfig c;
  c.min_W = Eigen::Vector3d(-3.0, -2.0, 0.0);
  c.max_W = Eigen::Vector3d(3.0, 2.0, 2.5);
  c.goal_margin_m = 0.5;
  c.stop_margin_m = 0.25;
  c.brake_gain_per_s = 1.5;
  return c;
}
}  // namespace

TEST(Geofence, ClampsGoalInsideMargin) {
  Geofence f(box());
  const Eigen::Vector3d g = f.clampGoal(Eigen::Vector3d(10.0, -10.0, 1.0));
  EXPECT_DOUBLE_EQ(g.x(), 2.5);
  EXPECT_DOUBLE_EQ(g.y(), -1.5);
  EXPECT_DOUBLE_EQ(g.z(), 1.0);
  const Eigen::Vector3d inside(0.3, 0.2, 1.2);
  EXPECT_TRUE(f.clampGoal(inside).isApprox(inside));
}

TEST(Geofence, InwardVelocityUntouchedOutwardLimited) {
  Geofence f(box());
  bool limited = true;
  const Eigen::Vector3d p(2.5, 0.0, 1.0);  // 0.5 m from the +x wall, 0.25 m before the stop line
  Eigen::Vector3d v = f.limitVelocity(p, Eigen::Vector3d(-2.0, 0.3, 0.0), &limited);
  EXPECT_FALSE(limited);
  EXPECT_DOUBLE_EQ(v.x(), -2.0);
  v = f.limitVelocity(p, Eigen::Vector3d(2.0, 0.3, 0.0), &limited);
  EXPECT_TRUE(limited);
  EXPECT_NEAR(v.x(), 1.5 * 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(v.y(), 0.3);
}

TEST(Geofence, OutsideTheStopLinePushesBack) {
  Geofence f(box());
  const Eigen::Vector3d p(3.2, -2.1, 1.0);  // outside on +x and -y
  const Eigen::Vector3d v = f.limitVelocity(p, Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_LT(v.x(), 0.0);
  EXPECT_GT(v.y(), 0.0);
  EXPECT_FALSE(f.contains(p));
  EXPECT_LT(f.wallDistance(p), 0.0);
}

// Property: a point that moves with the limited velocity never leaves the box, whatever velocity is
// asked for (random, up to 5 m/s, changing every step), from any start inside the stop lines.
TEST(Geofence, RandomDesiredVelocitiesNeverLeaveTheBox) {
  Geofence f(box());
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double dt = 0.01;
  double closest = 1e9;
  for (int run = 0; run < 50; ++run) {
    Eigen::Vector3d p(2.0 * u(rng), 1.2 * u(rng), 1.2 + 0.8 * u(rng));
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d want = 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      p += dt * f.limitVelocity(p, want);
      ASSERT_TRUE(f.contains(p)) << "left the box at run " << run << " step " << k << ": " << p.transpose();
      closest = std::min(closest, f.wallDistance(p));
    }
  }
  EXPECT_GT(closest, 0.2);  // the stop margin is 0.25 m
}

TEST(Geofence, RejectsBadConfig) {
  GeofenceConfig c = box();
  c.min_W.x() = 4.0;
  EXPECT_THROW(Geofence{c}, std::invalid_argument);
  c = box();
  c.max_W.z() = std::nan("");
  EXPECT_THROW(Geofence{c}, std::invalid_argument);
  c = box();
  c.goal_margin_m = 1.5;  // z is 2.5 m tall
  EXPECT_THROW(Geofence{c}, std::invalid_argument);
  c = box();
  c.brake_gain_per_s = 0.0;
  EXPECT_THROW(Geofence{c}, std::invalid_argument);
}
