// rostest node for ObstacleMapNodelet (test/integration/obstacle_map.test): obstacles are published for
// each configured drone when its odom arrives, with the odom's stamp; the services change the map; mocap
// bodies become obstacles for the other drones only; a missing map file is refused naming the file.
#include "pf_tracker/AddObstacle.h"
#include "pf_tracker/BodyArray.h"
#include "pf_tracker/LoadMap.h"
#include "pf_tracker/MoveObstacle.h"
#include "pf_tracker/ObstacleArray.h"
#include "pf_tracker/RemoveObstacle.h"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <map>
#include <memory>

namespace {

using pf_tracker::ObstacleArray;

class MapNodeletTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const std::string d : {"drone1", "drone2"}) {
      odom_[d] = nh_.advertise<nav_msgs::Odometry>(d + "/odom", 5);
      subs_.push_back(nh_.subscribe<ObstacleArray>(d + "/obstacles", 5, [this, d](const ObstacleArray::ConstPtr& m) {
        last_[d] = m;
      }));
    }
    bodies_ = nh_.advertise<pf_tracker::BodyArray>("bodies", 5);
    markers_ = nh_.subscribe<visualization_msgs::MarkerArray>(
        "obstacle_map/map_markers", 1, [this](const visualization_msgs::MarkerArray::ConstPtr& m) { marker_msg_ = m; });
    ASSERT_TRUE(ros::service::waitForService("obstacle_map/add_obstacle", ros::Duration(20.0)));
    const ros::Time until = ros::Time::now() + ros::Duration(10.0);
    while (ros::ok() && ros::Time::now() < until &&
           (odom_["drone1"].getNumSubscribers() == 0 || odom_["drone2"].getNumSubscribers() == 0 ||
            bodies_.getNumSubscribers() == 0 || subs_[0].getNumPublishers() == 0 || subs_[1].getNumPublishers() == 0)) {
      ros::Duration(0.05).sleep();
      ros::spinOnce();
    }
  }

  // Publishes an odom for the drone and waits for the obstacles computed for exactly that stamp.
  ObstacleArray::ConstPtr obstaclesAt(const std::string& drone, double x, double y, double z) {
    nav_msgs::Odometry odom;
    odom.header.stamp = ros::Time::now();
    odom.header.frame_id = "world";
    odom.pose.pose.position.x = x;
    odom.pose.pose.position.y = y;
    odom.pose.pose.position.z = z;
    odom.pose.pose.orientation.w = 1.0;
    last_[drone].reset();
    odom_[drone].publish(odom);
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(5.0);
    while (ros::ok() && ros::WallTime::now() < until) {
      ros::spinOnce();
      if (last_[drone] && last_[drone]->header.stamp == odom.header.stamp) return last_[drone];
      ros::WallDuration(0.005).sleep();
    }
    return nullptr;
  }

  static const pf_tracker::Obstacle* find(const ObstacleArray& a, const std::string& id) {
    for (const auto& o : a.obstacles)
      if (o.id == id) return &o;
    return nullptr;
  }

  static pf_tracker::AddObstacle::Request sphere(const std::string& id, double x, double y, double z, double r) {
    pf_tracker::AddObstacle::Request req;
    req.id = id;
    req.shape = "sphere";
    req.dimensions = {r};
    req.pose.position.x = x;
    req.pose.position.y = y;
    req.pose.position.z = z;
    req.pose.orientation.w = 1.0;
    return req;
  }

  ros::NodeHandle nh_;
  std::map<std::string, ros::Publisher> odom_;
  std::vector<ros::Subscriber> subs_;
  std::map<std::string, ObstacleArray::ConstPtr> last_;
  ros::Publisher bodies_;
  ros::Subscriber markers_;
  visualization_msgs::MarkerArray::ConstPtr marker_msg_;
};

TEST_F(MapNodeletTest, PublishesObstaclesForEachConfiguredDroneOnItsOdom) {
  const auto a = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a) << "no obstacles for drone1";
  EXPECT_EQ(a->drone, "drone1");
  EXPECT_EQ(a->header.frame_id, "world");
  EXPECT_DOUBLE_EQ(a->influence_radius_m, 1.5);
  ASSERT_EQ(a->obstacles.size(), 1u);  // the crate; the lab walls are 4 m away
  EXPECT_EQ(a->obstacles[0].id, "crate");
  EXPECT_NEAR(a->obstacles[0].clearance_m, 1.0 - 0.2 - 0.3, 1e-9);
  EXPECT_NEAR(a->obstacles[0].normal.x, -1.0, 1e-9);

  // drone2 is in the corridor map (placed at x = 10, turned 90 deg): its walls are at x = 9.0 and 11.0.
  const auto b = obstaclesAt("drone2", 10.2, 0.3, 1.0);
  ASSERT_TRUE(b) << "no obstacles for drone2";
  EXPECT_EQ(b->drone, "drone2");
  ASSERT_EQ(b->obstacles.size(), 2u);
  EXPECT_NE(b->obstacles[0].id, b->obstacles[1].id);
  EXPECT_NEAR(b->obstacles[0].clearance_m, 0.8 - 0.3, 0.05);
  EXPECT_NEAR(b->obstacles[0].normal.x, -1.0, 0.05);
  EXPECT_NEAR(b->obstacles[1].clearance_m, 1.2 - 0.3, 0.05);
  EXPECT_NEAR(b->obstacles[1].normal.x, 1.0, 0.05);
}

TEST_F(MapNodeletTest, ReactsToAddMoveRemoveServices) {
  auto req = sphere("ball", 0.0, -1.0, 1.0, 0.2);
  pf_tracker::AddObstacle::Response res;
  ASSERT_TRUE(ros::service::call("obstacle_map/add_obstacle", req, res));
  EXPECT_TRUE(res.success) << res.message;
  auto a = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a);
  const auto* ball = find(*a, "ball");
  ASSERT_TRUE(ball) << "added obstacle not reported";
  EXPECT_NEAR(ball->clearance_m, 1.0 - 0.2 - 0.3, 1e-9);
  EXPECT_NEAR(ball->normal.y, 1.0, 1e-9);
  // The same id twice is refused with a reason.
  ASSERT_TRUE(ros::service::call("obstacle_map/add_obstacle", req, res));
  EXPECT_FALSE(res.success);
  EXPECT_NE(res.message.find("ball"), std::string::npos) << res.message;

  pf_tracker::MoveObstacle::Request mreq;
  pf_tracker::MoveObstacle::Response mres;
  mreq.id = "ball";
  mreq.pose = req.pose;
  mreq.pose.position.y = -0.7;
  mreq.velocity.x = 0.3;
  ASSERT_TRUE(ros::service::call("obstacle_map/move_obstacle", mreq, mres));
  EXPECT_TRUE(mres.success) << mres.message;
  a = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a);
  ball = find(*a, "ball");
  ASSERT_TRUE(ball);
  EXPECT_NEAR(ball->clearance_m, 0.7 - 0.2 - 0.3, 1e-9);
  EXPECT_NEAR(ball->velocity.x, 0.3, 1e-12);

  pf_tracker::RemoveObstacle::Request rreq;
  pf_tracker::RemoveObstacle::Response rres;
  rreq.id = "ball";
  ASSERT_TRUE(ros::service::call("obstacle_map/remove_obstacle", rreq, rres));
  EXPECT_TRUE(rres.success) << rres.message;
  a = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a);
  EXPECT_FALSE(find(*a, "ball"));
  ASSERT_TRUE(ros::service::call("obstacle_map/remove_obstacle", rreq, rres));
  EXPECT_FALSE(rres.success);
}

TEST_F(MapNodeletTest, MocapBodiesAreObstaclesForTheOtherDronesOnly) {
  pf_tracker::BodyArray bodies;
  bodies.header.stamp = ros::Time::now();
  for (const auto& [name, y] : std::vector<std::pair<std::string, double>>{{"drone1", 0.0}, {"drone2", -1.0}}) {
    pf_tracker::BodyState b;
    b.name = name;
    b.role = pf_tracker::BodyState::ROLE_DRONE;
    b.pose.position.y = y;
    b.pose.position.z = 1.0;
    b.pose.orientation.w = 1.0;
    b.twist.linear.y = name == "drone2" ? 0.5 : 0.0;
    bodies.bodies.push_back(b);
  }
  bodies_.publish(bodies);
  ros::Duration(0.3).sleep();
  const auto a = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a);
  EXPECT_FALSE(find(*a, "body:drone1")) << "a drone must not see itself";
  const auto* other = find(*a, "body:drone2");
  ASSERT_TRUE(other);
  EXPECT_NEAR(other->clearance_m, 1.0 - 0.3 - 0.3, 1e-9);
  EXPECT_NEAR(other->velocity.y, 0.5, 1e-12);
  bodies.bodies.clear();
  bodies_.publish(bodies);
  ros::Duration(0.3).sleep();
}

// Every target is an obstacle for every drone except the one tracking it (~drone_targets: drone1
// tracks person); drones come as kind DRONE with their centre, people as BODY.
TEST_F(MapNodeletTest, TargetsAreObstaclesForEveryDroneButTheirTracker) {
  pf_tracker::BodyArray bodies;
  bodies.header.stamp = ros::Time::now();
  struct B {
    std::string name;
    uint8_t role;
    double x, y;
  };
  for (const B& s : {B{"drone1", pf_tracker::BodyState::ROLE_DRONE, 0.0, 0.0},
                     B{"drone2", pf_tracker::BodyState::ROLE_DRONE, 0.0, -1.5},
                     B{"person", pf_tracker::BodyState::ROLE_TARGET, 1.0, 0.0}}) {
    pf_tracker::BodyState b;
    b.name = s.name;
    b.role = s.role;
    b.pose.position.x = s.x;
    b.pose.position.y = s.y;
    b.pose.position.z = 1.0;
    b.pose.orientation.w = 1.0;
    bodies.bodies.push_back(b);
  }
  bodies_.publish(bodies);
  ros::Duration(0.3).sleep();
  const auto a1 = obstaclesAt("drone1", 0.0, 0.0, 1.0);
  ASSERT_TRUE(a1);
  EXPECT_FALSE(find(*a1, "body:person")) << "the tracked person is not an obstacle for its own drone";
  const auto* peer = find(*a1, "body:drone2");
  ASSERT_TRUE(peer);
  EXPECT_EQ(peer->kind, pf_tracker::Obstacle::DRONE);
  EXPECT_NEAR(peer->center.y, -1.5, 1e-9);
  const auto a2 = obstaclesAt("drone2", 0.0, -1.5, 1.0);
  ASSERT_TRUE(a2);
  const auto* person = find(*a2, "body:person");
  ASSERT_TRUE(person) << "another drone's target is an obstacle";
  EXPECT_EQ(person->kind, pf_tracker::Obstacle::BODY);
  bodies.bodies.clear();
  bodies_.publish(bodies);
  ros::Duration(0.3).sleep();
}

TEST_F(MapNodeletTest, LoadMapAtRunTimeAndRefuseAMissingFileNamingIt) {
  pf_tracker::LoadMap::Request req;
  pf_tracker::LoadMap::Response res;
  req.file = "/nonexistent/missing_map.bt";
  ASSERT_TRUE(ros::service::call("obstacle_map/load_map", req, res));
  EXPECT_FALSE(res.success);
  EXPECT_NE(res.message.find("/nonexistent/missing_map.bt"), std::string::npos) << res.message;

  std::string config;
  ASSERT_TRUE(ros::param::get("obstacle_map/config_file", config));
  req.file = config.substr(0, config.find("test/integration")) + "maps/two_walls.bt";
  req.name = "corridor2";
  req.pose.position.x = -10.0;
  req.pose.orientation.w = 1.0;
  ASSERT_TRUE(ros::service::call("obstacle_map/load_map", req, res));
  EXPECT_TRUE(res.success) << res.message;
  const auto a = obstaclesAt("drone1", -10.0, 0.5, 1.0);  // walls at y = 1.0 and -1.0 around x = -10
  ASSERT_TRUE(a);
  ASSERT_EQ(a->obstacles.size(), 2u);
  EXPECT_EQ(a->obstacles[0].id.rfind("octomap:corridor2:", 0), 0u) << a->obstacles[0].id;
  EXPECT_NEAR(a->obstacles[0].clearance_m, 0.5 - 0.3, 0.05);

  // The map is republished for rviz: a cube list per layer, including the new one.
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(3.0);
  bool found = false;
  while (!found && ros::WallTime::now() < until) {
    ros::spinOnce();
    if (marker_msg_) {
      for (const auto& m : marker_msg_->markers) {
        if (m.ns == "octomap/corridor2" && m.type == visualization_msgs::Marker::CUBE_LIST && !m.points.empty()) found = true;
      }
    }
    ros::WallDuration(0.02).sleep();
  }
  EXPECT_TRUE(found) << "no cube list for the loaded layer on map_markers";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "obstacle_map_rostest");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
