// The scene markers built from messages (no master needed): what is drawn, where, in which colour.
#include "pf_tracker/ros/visualization_markers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using pf_tracker::BodyState;
using pf_tracker::ControllerState;
using pf_tracker::Scene;
using visualization_msgs::Marker;
namespace viz = pf_tracker::viz;

namespace {

nav_msgs::Odometry odomAt(double x, double y, double z, double yaw) {
  nav_msgs::Odometry o;
  o.header.stamp = ros::Time(10.0);
  o.pose.pose.position.x = x;
  o.pose.pose.position.y = y;
  o.pose.pose.position.z = z;
  o.pose.pose.orientation.z = std::sin(yaw / 2);
  o.pose.pose.orientation.w = std::cos(yaw / 2);
  return o;
}

std::vector<const Marker*> inNamespace(const visualization_msgs::MarkerArray& a, const std::string& ns) {
  std::vector<const Marker*> out;
  for (const auto& m : a.markers) {
    if (m.ns == ns) {
      out.push_back(&m);
    }
  }
  return out;
}

Scene trackingDrone(const viz::VisualizationConfig& cfg) {
  Scene scene;
  auto& d = scene.drones.emplace("drone1", pf_tracker::DroneScene(cfg)).first->second;
  d.colour_index = 1;
  d.odom = odomAt(1.0, 2.0, 1.5, M_PI / 2);
  pf_tracker::addToTrail(d, *d.odom);
  auto later = odomAt(1.5, 2.0, 1.5, M_PI / 2);
  later.header.stamp = ros::Time(11.0);
  pf_tracker::addToTrail(d, later);
  ControllerState s;
  s.mode = ControllerState::TRACK;
  s.mode_name = "TRACK";
  s.battery_percent = 64.0;
  s.link_state = "OK";
  s.v_attractive.x = 0.5;
  s.v_repulsive.y = -0.2;
  s.v_command.x = 0.4;
  s.goal.x = 3.0;
  s.goal.z = 1.0;
  d.state = s;
  return scene;
}

}  // namespace

TEST(VisualizationMarkers, StartsWithDeleteAllAndUsesTheFrame) {
  const viz::VisualizationConfig cfg;
  const auto a = pf_tracker::buildSceneMarkers(trackingDrone(cfg), cfg, "world", ros::Time(12.0));
  ASSERT_FALSE(a.markers.empty());
  EXPECT_EQ(a.markers.front().action, Marker::DELETEALL);
  for (const auto& m : a.markers) {
    EXPECT_EQ(m.header.frame_id, "world");
  }
}

TEST(VisualizationMarkers, DroneBodyHeadingLabelVectorsTrail) {
  viz::VisualizationConfig cfg;
  cfg.hull_radius_m = 0.4;
  const auto a = pf_tracker::buildSceneMarkers(trackingDrone(cfg), cfg, "world", ros::Time(12.0));
  const auto body = inNamespace(a, "drone1/body");
  ASSERT_EQ(body.size(), 1U);
  EXPECT_EQ(body[0]->type, Marker::CYLINDER);
  EXPECT_DOUBLE_EQ(body[0]->scale.x, 0.8);
  EXPECT_DOUBLE_EQ(body[0]->pose.position.x, 1.0);
  EXPECT_DOUBLE_EQ(body[0]->pose.position.z, 1.5);
  EXPECT_FLOAT_EQ(body[0]->color.g, viz::droneColour(1).g);
  const auto heading = inNamespace(a, "drone1/heading");
  ASSERT_EQ(heading.size(), 1U);
  ASSERT_EQ(heading[0]->points.size(), 2U);
  EXPECT_NEAR(heading[0]->points[1].y - heading[0]->points[0].y, cfg.heading_length_m, 1e-9);  // yaw 90 deg
  const auto label = inNamespace(a, "drone1/label");
  ASSERT_EQ(label.size(), 1U);
  EXPECT_NE(label[0]->text.find("TRACK"), std::string::npos);
  EXPECT_NE(label[0]->text.find("64 %"), std::string::npos);
  EXPECT_EQ(inNamespace(a, "drone1/vectors").size(), 3U);  // attractive, repulsive, command
  EXPECT_EQ(inNamespace(a, "drone1/goal").size(), 1U);
  const auto trail = inNamespace(a, "drone1/trail");
  ASSERT_EQ(trail.size(), 1U);
  EXPECT_EQ(trail[0]->points.size(), 2U);
}

TEST(VisualizationMarkers, InvalidOrMissingOdometryDrawsNoDrone) {
  const viz::VisualizationConfig cfg;
  Scene scene = trackingDrone(cfg);
  scene.drones.at("drone1").odom->pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  auto a = pf_tracker::buildSceneMarkers(scene, cfg, "world", ros::Time(12.0));
  EXPECT_TRUE(inNamespace(a, "drone1/body").empty());
  scene.drones.at("drone1").odom.reset();
  a = pf_tracker::buildSceneMarkers(scene, cfg, "world", ros::Time(12.0));
  EXPECT_EQ(a.markers.size(), 1U);  // only the DELETEALL
}

TEST(VisualizationMarkers, TargetsStandoffAndObstacleShapes) {
  viz::VisualizationConfig cfg;
  cfg.standoff_radius_m = 1.25;
  Scene scene;
  pf_tracker::BodyArray bodies;
  BodyState t;
  t.name = "person";
  t.role = BodyState::ROLE_TARGET;
  t.pose.position.x = 2.0;
  t.pose.position.z = 1.0;
  t.pose.orientation.w = 1.0;
  BodyState box;
  box.name = "table";
  box.role = BodyState::ROLE_OBSTACLE;
  box.shape = "box";
  box.dimensions = {1.0, 0.5, 0.8};
  box.pose.orientation.w = 1.0;
  BodyState broken = box;
  broken.dimensions = {1.0, 0.5};  // a box needs three
  BodyState drone;
  drone.role = BodyState::ROLE_DRONE;
  bodies.bodies = {t, box, broken, drone};
  scene.bodies = bodies;
  const auto a = pf_tracker::buildSceneMarkers(scene, cfg, "world", ros::Time(1.0));
  const auto circle = inNamespace(a, "standoff");
  ASSERT_EQ(circle.size(), 1U);
  for (const auto& p : circle[0]->points) {
    EXPECT_NEAR(std::hypot(p.x - 2.0, p.y), 1.25, 1e-9);
  }
  const auto targets = inNamespace(a, "targets");
  ASSERT_EQ(targets.size(), 2U);  // sphere and name
  EXPECT_EQ(targets[0]->type, Marker::SPHERE);
  EXPECT_FLOAT_EQ(targets[0]->color.r, viz::targetColour().r);
  const auto obstacles = inNamespace(a, "obstacles");
  ASSERT_EQ(obstacles.size(), 1U);  // the malformed box is not drawn
  EXPECT_EQ(obstacles[0]->type, Marker::CUBE);
  EXPECT_NEAR(obstacles[0]->scale.z, 0.8, 0.011);  // drawn a hair smaller, see kObstacleInset_m
}
