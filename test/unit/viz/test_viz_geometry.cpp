#include "pf_tracker/core/viz/viz_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <tuple>

namespace viz = pf_tracker::viz;

TEST(VizGeometry, CircleIsClosedAndOnRadius) {
  const Eigen::Vector3d c(1.0, -2.0, 0.5);
  const auto pts = viz::horizontalCircle_W(c, 1.5, 24);
  ASSERT_EQ(pts.size(), 25U);
  EXPECT_TRUE(pts.front().isApprox(pts.back()));
  for (const auto& p : pts) {
    EXPECT_NEAR((p - c).norm(), 1.5, 1e-12);
    EXPECT_DOUBLE_EQ(p.z(), 0.5);
  }
  EXPECT_THROW(viz::horizontalCircle_W(c, 0.0, 24), std::invalid_argument);
  EXPECT_THROW(viz::horizontalCircle_W(c, 1.0, 2), std::invalid_argument);
  EXPECT_THROW(viz::horizontalCircle_W(Eigen::Vector3d(NAN, 0, 0), 1.0, 8), std::invalid_argument);
}

TEST(VizGeometry, ArrowsScaleAndSkipTinyOrInvalidVectors) {
  const Eigen::Vector3d start(0.0, 0.0, 1.0);
  const auto end = viz::vectorArrowEnd_W(start, Eigen::Vector3d(0.5, 0.0, 0.0), 2.0, 0.01);
  ASSERT_TRUE(end.has_value());
  EXPECT_TRUE(end->isApprox(Eigen::Vector3d(1.0, 0.0, 1.0)));
  EXPECT_FALSE(viz::vectorArrowEnd_W(start, Eigen::Vector3d(0.005, 0.0, 0.0), 2.0, 0.01).has_value());
  EXPECT_FALSE(viz::vectorArrowEnd_W(start, Eigen::Vector3d::Zero(), 2.0, 0.0).has_value());
  EXPECT_FALSE(viz::vectorArrowEnd_W(start, Eigen::Vector3d(NAN, 0.0, 0.0), 2.0, 0.01).has_value());
}

TEST(VizGeometry, HeadingAndYawAgree) {
  for (double yaw = -3.0; yaw <= 3.0; yaw += 0.25) {
    const double w = std::cos(yaw / 2), z = std::sin(yaw / 2);
    EXPECT_NEAR(viz::yawOf(w, 0.0, 0.0, z), yaw, 1e-12);
    const Eigen::Vector3d e = viz::headingEnd_W(Eigen::Vector3d(1, 1, 1), yaw, 2.0);
    EXPECT_NEAR(std::atan2(e.y() - 1.0, e.x() - 1.0), yaw, 1e-12);
    EXPECT_NEAR((e - Eigen::Vector3d(1, 1, 1)).norm(), 2.0, 1e-12);
  }
  EXPECT_THROW(viz::yawOf(0.0, 0.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(viz::yawOf(NAN, 0.0, 0.0, 0.0), std::invalid_argument);
}

TEST(VizGeometry, LabelShowsModeBatteryAndBadLink) {
  EXPECT_EQ(viz::droneLabel("drone1", "TRACK", 87.4, "OK"), "drone1\nTRACK  87 %");
  EXPECT_EQ(viz::droneLabel("drone2", "LANDED", -1.0, "OK"), "drone2\nLANDED  ?");
  EXPECT_EQ(viz::droneLabel("d", "HOVER", 50.0, "NO_NAVDATA"), "d\nHOVER  50 %\nNO_NAVDATA");
  EXPECT_EQ(viz::droneLabel("d", "", NAN, ""), "d\n?  ?");
}

TEST(VizGeometry, DroneColoursAreDistinctAndAvoidTargetAndObstacle) {
  std::set<std::tuple<float, float, float>> seen;
  const auto far = [](const viz::Rgba& a, const viz::Rgba& b) {
    return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b) > 0.4F;
  };
  for (std::size_t i = 0; i < viz::droneColourCount(); ++i) {
    const auto c = viz::droneColour(i);
    EXPECT_TRUE(seen.insert({c.r, c.g, c.b}).second) << "colour " << i << " repeats";
    EXPECT_TRUE(far(c, viz::targetColour())) << i;
    EXPECT_TRUE(far(c, viz::obstacleColour())) << i;
  }
  const auto a = viz::droneColour(0), b = viz::droneColour(viz::droneColourCount());
  EXPECT_EQ(a.r, b.r);  // cycles
}

TEST(VizGeometry, TrailKeepsHorizonSpacingAndResetsOnTimeJump) {
  viz::Trail trail(2.0, 0.1, 1000);
  for (int i = 0; i <= 40; ++i) {
    trail.add(0.1 * i, Eigen::Vector3d(0.2 * i, 0.0, 1.0));  // 2 m/s
  }
  const auto pts = trail.points();
  ASSERT_FALSE(pts.empty());
  EXPECT_NEAR(pts.back().x(), 8.0, 1e-9);
  EXPECT_GE(pts.front().x(), 8.0 - 2.0 * 2.0 - 1e-9);  // nothing older than 2 s
  EXPECT_EQ(pts.size(), 21U);
  // closer than the minimal spacing: skipped
  trail.add(0.1 * 40, Eigen::Vector3d(8.01, 0.0, 1.0));
  EXPECT_EQ(trail.size(), 21U);
  trail.add(4.1, Eigen::Vector3d(NAN, 0.0, 1.0));
  EXPECT_EQ(trail.rejected(), 1U);
  trail.add(1.0, Eigen::Vector3d(0.0, 0.0, 0.0));  // restart
  EXPECT_EQ(trail.size(), 1U);
  viz::Trail bounded(100.0, 0.0, 5);
  for (int i = 0; i < 20; ++i) {
    bounded.add(i, Eigen::Vector3d(i, 0, 0));
  }
  EXPECT_EQ(bounded.size(), 5U);
  EXPECT_DOUBLE_EQ(bounded.points().front().x(), 15.0);
  EXPECT_THROW(viz::Trail(0.0, 0.1, 10), std::invalid_argument);
}

TEST(VizGeometry, FleetFromTopicNames) {
  const std::vector<std::string> topics = {"/drone2/controller/state", "/drone1/controller/state",
                                           "/drone1/odom", "/lab/drone3/controller/state",
                                           "/controller/state", "//controller/state",
                                           "/drone1/controller/state", "/x/controller/states"};
  const auto names = viz::dronesFromTopics(topics, "controller/state");
  ASSERT_EQ(names.size(), 3U);
  EXPECT_EQ(names[0], "drone1");
  EXPECT_EQ(names[1], "drone2");
  EXPECT_EQ(names[2], "lab/drone3");
}

TEST(VizGeometry, ConfigValidationNamesField) {
  viz::VisualizationConfig cfg;
  EXPECT_NO_THROW(cfg.validate());
  cfg.hull_radius_m = -1.0;
  try {
    cfg.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hull_radius_m"), std::string::npos);
  }
  cfg = viz::VisualizationConfig{};
  cfg.circle_segments = 2;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
}
