// VisualizationNodelet (see include/pf_tracker/ros/visualization_nodelet.hpp).
#include "pf_tracker/ros/visualization_nodelet.hpp"

#include <pluginlib/class_list_macros.hpp>
#include <ros/master.h>

#include <algorithm>
#include <stdexcept>

namespace pf_tracker {

void VisualizationNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param("hull_radius_m", cfg_.hull_radius_m, cfg_.hull_radius_m);
  pnh.param("standoff_radius_m", cfg_.standoff_radius_m, cfg_.standoff_radius_m);
  pnh.param("target_radius_m", cfg_.target_radius_m, cfg_.target_radius_m);
  pnh.param("vector_scale_s", cfg_.vector_scale_s, cfg_.vector_scale_s);
  pnh.param("trail_horizon_s", cfg_.trail_horizon_s, cfg_.trail_horizon_s);
  pnh.param("trail_min_spacing_m", cfg_.trail_min_spacing_m, cfg_.trail_min_spacing_m);
  pnh.param("label_height_m", cfg_.label_height_m, cfg_.label_height_m);
  pnh.param("publish_rate_hz", cfg_.publish_rate_hz, cfg_.publish_rate_hz);
  pnh.param<std::string>("frame_id", frame_id_, "world");
  pnh.param<std::string>("bodies_topic", bodies_topic_, "bodies");
  pnh.param<std::string>("state_suffix", state_suffix_, "controller/state");
  cfg_.validate();  // throws naming the bad parameter: fail loudly in onInit
  std::vector<std::string> drones;
  pnh.param("drones", drones, drones);
  for (const auto& name : drones) {
    if (name.empty() || name.front() == '/') {
      throw std::invalid_argument("~drones entries must be relative names, got '" + name + "'");
    }
  }

  pub_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 1);
  bodies_sub_ = nh.subscribe(bodies_topic_, 1, &VisualizationNodelet::onBodies, this);
  if (drones.empty()) {
    // No fleet given: every "/<name>/controller/state" on the master is a drone.
    discover_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { discover(); });
  } else {
    setFleet(drones);
  }
  publish_timer_ = nh.createTimer(ros::Duration(1.0 / cfg_.publish_rate_hz),
                                  [this](const ros::TimerEvent&) { publish(); });
  NODELET_INFO("visualization: %s, markers on %s", drones.empty() ? "discovering drones" : "fixed fleet",
               pub_.getTopic().c_str());
}

void VisualizationNodelet::discover() {
  ros::master::V_TopicInfo topics;
  if (!ros::master::getTopics(topics)) {
    NODELET_WARN_THROTTLE(10.0, "visualization: cannot list topics on the master");
    return;
  }
  std::vector<std::string> names;
  for (const auto& t : topics) {
    names.push_back(t.name);
  }
  setFleet(viz::dronesFromTopics(names, state_suffix_));
}

void VisualizationNodelet::setFleet(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  std::lock_guard<std::mutex> lock(mutex_);
  ros::NodeHandle& nh = getNodeHandle();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    auto it = scene_.drones.find(name);
    if (it == scene_.drones.end()) {
      it = scene_.drones.emplace(name, DroneScene(cfg_)).first;
      DroneSubs& s = subs_[name];
      s.state = nh.subscribe<ControllerState>(name + "/" + state_suffix_, 1,
                                              [this, name](const ControllerState::ConstPtr& m) {
                                                std::lock_guard<std::mutex> l(mutex_);
                                                scene_.drones.at(name).state = *m;
                                              });
      s.odom = nh.subscribe<nav_msgs::Odometry>(name + "/odom", 5, [this, name](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> l(mutex_);
        DroneScene& d = scene_.drones.at(name);
        d.odom = *m;
        addToTrail(d, *m);
      });
      s.obstacles = nh.subscribe<ObstacleArray>(name + "/obstacles", 1,
                                                [this, name](const ObstacleArray::ConstPtr& m) {
                                                  std::lock_guard<std::mutex> l(mutex_);
                                                  scene_.drones.at(name).obstacles = *m;
                                                });
      NODELET_INFO("visualization: drawing drone '%s'", name.c_str());
    }
    it->second.colour_index = i;  // sorted order: the control panel uses the same colours
  }
}

void VisualizationNodelet::onBodies(const BodyArray::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  scene_.bodies = *msg;
  for (const auto& body : msg->bodies) {
    if (body.role != BodyState::ROLE_TARGET) {
      continue;
    }
    auto it = scene_.target_trails.find(body.name);
    if (it == scene_.target_trails.end()) {
      it = scene_.target_trails
               .emplace(body.name, viz::Trail(cfg_.trail_horizon_s, cfg_.trail_min_spacing_m, cfg_.trail_max_points))
               .first;
    }
    it->second.add(body.header.stamp.toSec(), {body.pose.position.x, body.pose.position.y, body.pose.position.z});
  }
}

void VisualizationNodelet::publish() {
  if (pub_.getNumSubscribers() == 0) {
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  pub_.publish(buildSceneMarkers(scene_, cfg_, frame_id_, ros::Time::now()));
}

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::VisualizationNodelet, nodelet::Nodelet)
