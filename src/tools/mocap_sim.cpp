// mocap_sim: the simulated motion-capture system. Observes the ground truth of every configured body
// (/sim/<name>/truth, nav_msgs/Odometry in the world frame, from the AR.Drone emulator and target_sim)
// and publishes tf <world_frame> -> <body frame> at ~rate, each frame captured `latency` before it is
// published (stamp = capture time, as real mocap drivers stamp), with seeded Gaussian noise and
// occlusion episodes (random and/or scripted). All bodies visible in a frame go out in one TFMessage.
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <stdexcept>
#include <vector>

#include "pf_tracker/core/mocap/body_config.hpp"
#include "pf_tracker/core/sim/body_filter_sim.hpp"
#include "pf_tracker/core/util/validation.hpp"
#include "pf_tracker/ros/mocap_conversions.hpp"

namespace {

using namespace pf_tracker;

double xmlDouble(XmlRpc::XmlRpcValue& v, const std::string& what) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  throw std::invalid_argument("mocap_sim: " + what + " must be a number");
}

// ~occlusions: [{body: target1, start: 2.0, duration: 1.0}, ...], start in s since mocap_sim started.
std::vector<OcclusionEpisode> loadOcclusions(const ros::NodeHandle& pnh) {
  std::vector<OcclusionEpisode> out;
  XmlRpc::XmlRpcValue list;
  if (!pnh.getParam("occlusions", list)) return out;
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) throw std::invalid_argument("mocap_sim: ~occlusions must be a list");
  for (int i = 0; i < list.size(); ++i) {
    const std::string where = "~occlusions[" + std::to_string(i) + "]";
    XmlRpc::XmlRpcValue& e = list[i];
    if (e.getType() != XmlRpc::XmlRpcValue::TypeStruct || !e.hasMember("body") || !e.hasMember("start") ||
        !e.hasMember("duration")) {
      throw std::invalid_argument("mocap_sim: " + where + " needs body, start and duration");
    }
    out.push_back({static_cast<std::string>(e["body"]), xmlDouble(e["start"], where + ".start"),
                   xmlDouble(e["duration"], where + ".duration")});
  }
  return out;
}

class MocapSim {
 public:
  MocapSim(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    std::string file;
    if (!pnh.getParam("bodies_file", file)) throw std::invalid_argument("mocap_sim: ~bodies_file is required");
    bodies_ = loadBodiesFile(file);
    world_frame_ = pnh.param<std::string>("world_frame", "world");
    MocapSimConfig c;
    pnh.param("rate", c.rate_hz, c.rate_hz);
    pnh.param("latency", c.latency_s, c.latency_s);
    pnh.param("position_noise", c.position_noise_m, c.position_noise_m);
    c.orientation_noise_rad = pnh.param("orientation_noise_deg", 0.1) * M_PI / 180.0;
    pnh.param("occlusion_rate", c.occlusion_rate_hz, c.occlusion_rate_hz);
    pnh.param("occlusion_min", c.occlusion_min_s, c.occlusion_min_s);
    pnh.param("occlusion_max", c.occlusion_max_s, c.occlusion_max_s);
    c.seed = static_cast<std::uint32_t>(pnh.param("seed", 1));
    c.scripted = loadOcclusions(pnh);
    const double truth_timeout_s = pnh.param("truth_timeout", 0.1);
    requirePositive("mocap_sim truth_timeout", truth_timeout_s);
    std::vector<std::string> names;
    for (const auto& b : bodies_) names.push_back(b.name);
    observer_ = std::make_unique<MocapObserver>(c, names);  // validates c
    history_.assign(bodies_.size(), PoseHistory(1.0, truth_timeout_s));
    ros::NodeHandle sim_nh(nh, "sim");
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      ros::NodeHandle body_nh(sim_nh, bodies_[i].name);
      subs_.push_back(body_nh.subscribe<nav_msgs::Odometry>(
          "truth", 50, [this, i](const nav_msgs::Odometry::ConstPtr& m) { onTruth(i, *m); },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    }
    start_ = ros::Time::now();
    timer_ = nh.createTimer(ros::Duration(1.0 / c.rate_hz), &MocapSim::onFrame, this);
    ROS_INFO("mocap_sim: %zu bodies, %.0f Hz, latency %.1f ms, noise %.2f mm / %.2f deg, seed %u, %zu scripted occlusions",
             bodies_.size(), c.rate_hz, c.latency_s * 1e3, c.position_noise_m * 1e3,
             c.orientation_noise_rad * 180.0 / M_PI, c.seed, c.scripted.size());
  }

 private:
  void onTruth(std::size_t i, const nav_msgs::Odometry& m) {
    if (!history_[i].add(m.header.stamp.toSec(), toEigen(m.pose.pose.position), toEigen(m.pose.pose.orientation),
                         toEigen(m.twist.twist.linear))) {
      ROS_WARN_THROTTLE(5.0, "mocap_sim: truth of %s rejected (non-finite or not newer)", bodies_[i].name.c_str());
    }
  }

  void onFrame(const ros::TimerEvent&) {
    const ros::Time capture = ros::Time::now() - ros::Duration(observer_->config().latency_s);
    const double t_sim = (capture - start_).toSec();
    std::vector<geometry_msgs::TransformStamped> frame;
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      const auto truth = history_[i].at(capture.toSec());
      if (!truth) continue;  // no truth yet (or it stopped): the camera sees nothing
      const auto seen = observer_->observe(i, t_sim, truth->first, truth->second);
      if (!seen) continue;  // occluded
      geometry_msgs::TransformStamped t;
      t.header.stamp = capture;
      t.header.frame_id = world_frame_;
      t.child_frame_id = bodies_[i].frame;
      const geometry_msgs::Pose p = toPoseMsg(seen->first, seen->second);
      t.transform.translation.x = p.position.x;
      t.transform.translation.y = p.position.y;
      t.transform.translation.z = p.position.z;
      t.transform.rotation = p.orientation;
      frame.push_back(t);
    }
    if (!frame.empty()) broadcaster_.sendTransform(frame);
  }

  std::vector<BodyConfig> bodies_;
  std::string world_frame_;
  std::unique_ptr<MocapObserver> observer_;
  std::vector<PoseHistory> history_;
  std::vector<ros::Subscriber> subs_;
  tf2_ros::TransformBroadcaster broadcaster_;
  ros::Time start_;
  ros::Timer timer_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "mocap_sim");
  ros::NodeHandle nh, pnh("~");
  try {
    MocapSim sim(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("mocap_sim: %s", e.what());
    return 1;
  }
  return 0;
}
