// Runs the VisualizationNodelet as a plain node, in its own process (rviz-bound work stays out of the
// control manager). The loader gets a factory that makes the class directly, no pluginlib lookup; the
// same class the nodelet library exports for managers.
#include "pf_tracker/ros/visualization_nodelet.hpp"

#include <boost/function.hpp>
#include <boost/make_shared.hpp>
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <string>
#include <vector>

int main(int argc, char** argv) {
  ros::init(argc, argv, "visualization");
  const boost::function<boost::shared_ptr<nodelet::Nodelet>(const std::string&)> factory =
      [](const std::string& type) -> boost::shared_ptr<nodelet::Nodelet> {
    if (type != "pf_tracker/VisualizationNodelet") {
      return nullptr;
    }
    return boost::make_shared<pf_tracker::VisualizationNodelet>();
  };
  nodelet::Loader loader(factory);
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "pf_tracker/VisualizationNodelet", ros::names::getRemappings(), args)) {
    ROS_FATAL("visualization: could not start pf_tracker/VisualizationNodelet (see the messages above)");
    return 1;
  }
  ros::spin();
  return 0;
}
