// Test node of mocap_target_sim.test: drives target_sim through its service and its interactive
// marker feedback topic and checks the published ground truth.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <visualization_msgs/InteractiveMarkerFeedback.h>

#include <cmath>

#include "pf_tracker/TargetControl.h"

namespace {

nav_msgs::Odometry g_truth;
int g_count = 0;

void wait(double s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(s);
  while (ros::ok() && ros::WallTime::now() < end) {
    ros::spinOnce();
    ros::WallDuration(0.002).sleep();
  }
}

double speed() { return std::hypot(g_truth.twist.twist.linear.x, g_truth.twist.twist.linear.y); }
double radius() { return std::hypot(g_truth.pose.pose.position.x, g_truth.pose.pose.position.y); }

bool control(std::uint8_t command, const std::string& name, std::string* message = nullptr) {
  pf_tracker::TargetControl srv;
  srv.request.command = command;
  srv.request.name = name;
  EXPECT_TRUE(ros::service::call("/target_sim/control", srv));
  if (message) *message = srv.response.message;
  return srv.response.success;
}

using Req = pf_tracker::TargetControl::Request;

TEST(TargetSim, RunsPausesResetsAndStarts) {
  ASSERT_GT(g_count, 50) << "no truth from target_sim";
  EXPECT_NEAR(speed(), 1.0, 1e-6);
  EXPECT_NEAR(radius(), 1.0, 1e-6);
  EXPECT_EQ(g_truth.header.frame_id, "world");

  ASSERT_TRUE(control(Req::PAUSE, "mover"));
  wait(0.2);
  const double x = g_truth.pose.pose.position.x, y = g_truth.pose.pose.position.y;
  wait(0.5);
  EXPECT_EQ(speed(), 0.0) << "paused body reports a velocity";
  EXPECT_NEAR(g_truth.pose.pose.position.x, x, 1e-9);
  EXPECT_NEAR(g_truth.pose.pose.position.y, y, 1e-9);

  ASSERT_TRUE(control(Req::RESET, ""));
  wait(0.2);
  EXPECT_NEAR(g_truth.pose.pose.position.x, 1.0, 1e-9) << "reset returns to the trajectory start";
  EXPECT_NEAR(g_truth.pose.pose.position.y, 0.0, 1e-9);

  ASSERT_TRUE(control(Req::START, "mover"));
  wait(0.5);
  EXPECT_NEAR(speed(), 1.0, 1e-6);
  EXPECT_GT(g_truth.pose.pose.position.y, 0.2) << "moving counter-clockwise again";

  std::string msg;
  EXPECT_FALSE(control(Req::START, "nobody", &msg));
  EXPECT_NE(msg.find("nobody"), std::string::npos) << msg;
  EXPECT_FALSE(control(7, "", &msg));
}

TEST(TargetSim, DraggingTheMarkerMovesTheBody) {
  ros::NodeHandle nh;
  ros::Publisher fb = nh.advertise<visualization_msgs::InteractiveMarkerFeedback>("/target_sim/feedback", 10);
  wait(1.0);  // let target_sim connect
  visualization_msgs::InteractiveMarkerFeedback f;
  f.marker_name = "mover";
  f.event_type = visualization_msgs::InteractiveMarkerFeedback::POSE_UPDATE;
  f.header.frame_id = "world";
  f.pose.orientation.w = 1.0;
  for (int i = 0; i <= 10; ++i) {  // a drag from (2, 2) to (3, 3)
    f.pose.position.x = f.pose.position.y = 2.0 + 0.1 * i;
    f.pose.position.z = 5.0;  // ignored: dragging is horizontal
    fb.publish(f);
    wait(0.02);
  }
  wait(0.5);
  EXPECT_NEAR(g_truth.pose.pose.position.x, 3.0, 1e-6);
  EXPECT_NEAR(g_truth.pose.pose.position.y, 3.0, 1e-6);
  EXPECT_NEAR(g_truth.pose.pose.position.z, 1.0, 1e-6);
  EXPECT_EQ(speed(), 0.0) << "a dropped body stands still";
  ASSERT_TRUE(control(Req::START, "mover"));
  wait(0.3);
  EXPECT_NEAR(radius(), 1.0, 1e-6) << "START returns the body to its trajectory";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "mocap_target_sim_check");
  ros::NodeHandle nh;
  ros::Subscriber s = nh.subscribe<nav_msgs::Odometry>(
      "/sim/mover/truth", 10,
      boost::function<void(const nav_msgs::Odometry::ConstPtr&)>([](const nav_msgs::Odometry::ConstPtr& m) {
        g_truth = *m;
        ++g_count;
      }));
  if (!ros::service::waitForService("/target_sim/control", ros::Duration(20.0))) return 1;
  wait(1.0);
  return RUN_ALL_TESTS();
}
