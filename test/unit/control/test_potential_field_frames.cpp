// frames.hpp: world-to-body (corrected paper eq. 11) at hand-computed headings, yaw wrapping across
// +-pi, and saturation that keeps the direction.
#include "pf_tracker/core/control/frames.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using pf_tracker::bodyToWorld;
using pf_tracker::saturate;
using pf_tracker::saturateHorizontal;
using pf_tracker::worldToBody;
using pf_tracker::wrapAngle;

namespace {
void expectVec(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const char* what) {
  EXPECT_LT((a - b).norm(), 1e-12) << what << ": " << a.transpose() << " vs " << b.transpose();
}
}  // namespace

TEST(Frames, WorldToBodyAtHandComputedHeadings) {
  const Eigen::Vector3d v_W(1.0, 2.0, 3.0);
  // Heading 0: body axes are the world axes.
  expectVec(worldToBody(v_W, 0.0), Eigen::Vector3d(1.0, 2.0, 3.0), "0 deg");
  // Heading +90 deg (nose along world +y): world +y is forward, world +x is to the right (-y body).
  expectVec(worldToBody(v_W, M_PI / 2), Eigen::Vector3d(2.0, -1.0, 3.0), "90 deg");
  // Heading 180 deg: everything reversed in the plane.
  expectVec(worldToBody(v_W, M_PI), Eigen::Vector3d(-1.0, -2.0, 3.0), "180 deg");
  // Heading -90 deg (nose along world -y): world +x is to the left.
  expectVec(worldToBody(v_W, -M_PI / 2), Eigen::Vector3d(-2.0, 1.0, 3.0), "-90 deg");
  // The printed eq. 11 (p_d in both terms) would give equal x and y components at 45 deg for any v;
  // the corrected one does not.
  const Eigen::Vector3d b45 = worldToBody(Eigen::Vector3d(1.0, 0.0, 0.0), M_PI / 4);
  EXPECT_NEAR(b45.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(b45.y(), -std::sqrt(0.5), 1e-12);
}

TEST(Frames, BodyToWorldInvertsWorldToBody) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d v(u(rng), u(rng), u(rng));
    const double yaw = u(rng);
    expectVec(bodyToWorld(worldToBody(v, yaw), yaw), v, "round trip");
    EXPECT_NEAR(worldToBody(v, yaw).norm(), v.norm(), 1e-12);
  }
}

TEST(Frames, YawWrapAcrossPi) {
  EXPECT_DOUBLE_EQ(wrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrapAngle(M_PI), M_PI);    // the interval is (-pi, pi]
  EXPECT_DOUBLE_EQ(wrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(wrapAngle(M_PI + 0.1), -M_PI + 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(-M_PI - 0.1), M_PI - 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(3.0 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-7.5 * M_PI), 0.5 * M_PI, 1e-9);
  // A heading error across the cut: from 179 deg to -179 deg is +2 deg, not -358 deg.
  const double deg = M_PI / 180.0;
  EXPECT_NEAR(wrapAngle(-179.0 * deg - 179.0 * deg), 2.0 * deg, 1e-12);
  EXPECT_NEAR(wrapAngle(179.0 * deg + 179.0 * deg), -2.0 * deg, 1e-12);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int i = 0; i < 1000; ++i) {
    const double a = u(rng);
    const double w = wrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * M_PI), 0.0, 1e-9);
  }
  EXPECT_THROW(wrapAngle(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(Frames, SaturationKeepsDirection) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d v(u(rng), u(rng), u(rng));
    const double limit = std::abs(u(rng)) / 2.0;
    const Eigen::Vector3d s = saturate(v, limit);
    if (v.norm() <= limit) {
      EXPECT_EQ(s, v);
    } else {
      EXPECT_NEAR(s.norm(), limit, 1e-9);
      EXPECT_NEAR(s.cross(v).norm(), 0.0, 1e-9 * v.norm());
      EXPECT_GE(s.dot(v), 0.0);
    }
    const Eigen::Vector3d h = saturateHorizontal(v, limit);
    EXPECT_EQ(h.z(), v.z());
    EXPECT_LE(h.head<2>().norm(), limit + 1e-9);
    EXPECT_NEAR(h.x() * v.y() - h.y() * v.x(), 0.0, 1e-9 * v.squaredNorm());
  }
  EXPECT_DOUBLE_EQ(saturate(-3.0, 2.0), -2.0);
  EXPECT_DOUBLE_EQ(saturate(1.5, 2.0), 1.5);
  try {
    saturate(Eigen::Vector3d(1, 0, 0), -1.0);
    FAIL() << "negative limit accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_norm"), std::string::npos);
  }
}
