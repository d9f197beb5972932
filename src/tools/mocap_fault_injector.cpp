// mocap_fault_injector: sits between a mocap driver's tf and the MocapNodelet and injects scheduled
// faults per body (core MocapFaultInjector): off, stuck, garbage, jump, axis_flip, y_up, swap, slow,
// delayed, intermittent. Works with any mocap driver that publishes world -> body tf: remap the
// driver's /tf to ~input.
//
// Topics: ~input (tf2_msgs/TFMessage, default /mocap_raw/tf) -> ~output (default /tf).
// Parameters (private):
//   faults_file  YAML list of faults (see core/faults/mocap_faults.hpp), or
//   faults       the same list inline as a parameter (a YAML string)
//   world_frame  "world": only transforms from this parent are faulted; others pass unchanged
//   wait_for_start  false: the schedule's clock starts at the first message received; true: it starts
//                when ~start (std_srvs/Trigger) is called (a test triggers the fault at the moment it
//                wants, e.g. when the drone flies at 1 m/s); before that everything passes unchanged.
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pf_tracker/core/faults/mocap_faults.hpp"

namespace {

using pf_tracker::faults::MocapFaultInjector;
using pf_tracker::faults::MocapSample;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("mocap_fault_injector: cannot read ~faults_file '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Injector {
 public:
  Injector(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    std::string text, where;
    if (pnh.getParam("faults_file", where)) {
      text = readFile(where);
    } else if (pnh.getParam("faults", text)) {
      where = "~faults";
    } else {
      throw std::invalid_argument("mocap_fault_injector: set ~faults_file or ~faults (a YAML list of faults)");
    }
    injector_ = std::make_unique<MocapFaultInjector>(pf_tracker::faults::parseMocapFaults(text, where));
    world_frame_ = pnh.param<std::string>("world_frame", "world");
    wait_for_start_ = pnh.param("wait_for_start", false);
    start_srv_ = pnh.advertiseService("start", &Injector::onStart, this);
    pub_ = nh.advertise<tf2_msgs::TFMessage>(pnh.param<std::string>("output", "/tf"), 100);
    sub_ = nh.subscribe(pnh.param<std::string>("input", "/mocap_raw/tf"), 100, &Injector::onTf, this,
                        ros::TransportHints().tcpNoDelay());
    // Delayed faults release later than they arrive: a 1 kHz timer releases what is due.
    timer_ = nh.createWallTimer(ros::WallDuration(0.001), [this](const ros::WallTimerEvent&) { release(); });
    for (const auto& f : injector_->faults()) {
      ROS_INFO("mocap_fault_injector: %s on %s from %.2f s to %.2f s", toString(f.type), f.body.c_str(), f.start_s,
               f.end_s);
    }
  }

 private:
  // Seconds on the schedule's clock; negative (no fault active) until it has started.
  double now() {
    const ros::WallTime t = ros::WallTime::now();
    if (start_.isZero()) {
      if (wait_for_start_) return -1.0;
      start_ = t;
    }
    return (t - start_).toSec();
  }

  bool onStart(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    if (!start_.isZero()) {
      res.success = false;
      res.message = "the fault schedule is already running";
      return true;
    }
    start_ = ros::WallTime::now();
    ROS_INFO("mocap_fault_injector: fault schedule started");
    res.success = true;
    res.message = "fault schedule started";
    return true;
  }

  void onTf(const tf2_msgs::TFMessage::ConstPtr& msg) {
    std::vector<MocapSample> frame;
    tf2_msgs::TFMessage passthrough;
    for (const auto& t : msg->transforms) {
      if (t.header.frame_id != world_frame_ && t.header.frame_id != "/" + world_frame_) {
        passthrough.transforms.push_back(t);
        continue;
      }
      MocapSample s;
      s.body = t.child_frame_id;
      s.stamp_s = t.header.stamp.toSec();
      s.position_W = Eigen::Vector3d(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z);
      s.orientation_W = Eigen::Quaterniond(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
                                           t.transform.rotation.z);
      frame.push_back(s);
    }
    if (!passthrough.transforms.empty()) pub_.publish(passthrough);
    injector_->onFrame(now(), frame);
    release();
  }

  void release() {
    for (const auto& frame : injector_->popDue(now())) {
      tf2_msgs::TFMessage out;
      for (const MocapSample& s : frame) {
        geometry_msgs::TransformStamped t;
        t.header.frame_id = world_frame_;
        t.header.stamp = ros::Time(s.stamp_s);
        t.child_frame_id = s.body;
        t.transform.translation.x = s.position_W.x();
        t.transform.translation.y = s.position_W.y();
        t.transform.translation.z = s.position_W.z();
        t.transform.rotation.w = s.orientation_W.w();
        t.transform.rotation.x = s.orientation_W.x();
        t.transform.rotation.y = s.orientation_W.y();
        t.transform.rotation.z = s.orientation_W.z();
        out.transforms.push_back(t);
      }
      pub_.publish(out);
    }
  }

  std::unique_ptr<MocapFaultInjector> injector_;
  std::string world_frame_;
  ros::Publisher pub_;
  ros::Subscriber sub_;
  ros::WallTimer timer_;
  ros::ServiceServer start_srv_;
  ros::WallTime start_;
  bool wait_for_start_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "mocap_fault_injector");
  ros::NodeHandle nh, pnh("~");
  try {
    Injector injector(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("%s", e.what());
    return 1;
  }
  return 0;
}
