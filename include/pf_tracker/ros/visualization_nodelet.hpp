// VisualizationNodelet: subscribes to every drone's controller state, odometry and obstacles and to the
// mocap body array, and publishes the rviz scene as one MarkerArray (~markers) at a fixed, slow rate.
// Display only: nothing here is on the control path. Declared in a header so visualization_node can
// instantiate it directly, without a pluginlib lookup.
#pragma once

#include "pf_tracker/core/viz/viz_geometry.hpp"
#include "pf_tracker/ros/visualization_markers.hpp"

#include <nodelet/nodelet.h>
#include <ros/ros.h>

#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace pf_tracker {

class VisualizationNodelet : public nodelet::Nodelet {
 private:
  struct DroneSubs {
    ros::Subscriber state, odom, obstacles;
  };

  void onInit() override;
  void discover();
  void setFleet(std::vector<std::string> names);
  void onBodies(const BodyArray::ConstPtr& msg);
  void publish();

  viz::VisualizationConfig cfg_;
  std::string frame_id_, bodies_topic_, state_suffix_;
  ros::Publisher pub_;
  ros::Subscriber bodies_sub_;
  ros::Timer discover_timer_, publish_timer_;
  std::mutex mutex_;  // nodelet callbacks may run on several manager threads
  Scene scene_;
  std::map<std::string, DroneSubs> subs_;
};

}  // namespace pf_tracker
