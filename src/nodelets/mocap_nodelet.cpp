// MocapNodelet: motion capture via tf2 -> filtered pose and velocity per body, staleness.
//
// Inputs : /tf and /tf_static (tf2_msgs/TFMessage, processed directly: every transform
//          <world_frame> -> <body frame> is filtered once, at its own stamp, when it arrives), and
//          optionally a geometry_msgs/PoseStamped topic per body (pose_topic in the bodies file).
// Outputs: /<body>/odom (nav_msgs/Odometry; frame_id = child_frame_id = world_frame: pose and twist in
//          the world frame), published for every accepted sample while the body is usable;
//          mocap/bodies (pf_tracker/BodyArray) after every update and on watchdog ticks, stale flag
//          per body; /diagnostics (rate, age, rejection counters per body).
// A stale body (no accepted sample for stale_after) gets no odom (consumers see the odom stop and must
//          check its stamp) AND stale = true in mocap/bodies AND an ERROR diagnostic.
#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "pf_tracker/ros/mocap_tracker.hpp"

namespace pf_tracker {

class MocapNodelet : public nodelet::Nodelet {
 private:
  void onInit() override;
  void onTf(const tf2_msgs::TFMessage::ConstPtr& msg, bool is_static);
  void onPose(std::size_t body, const geometry_msgs::PoseStamped::ConstPtr& msg);
  void publishOdom(const std::vector<std::size_t>& bodies, double now_s);
  void publishArray(double now_s);
  void onWatchdog(const ros::TimerEvent&);

  std::unique_ptr<MocapTracker> tracker_;
  std::vector<ros::Publisher> odom_pubs_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher array_pub_;
  ros::Timer watchdog_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::vector<std::uint64_t> rejected_;  // jumps + invalid samples per body at the last watchdog tick
  double watchdog_period_s_ = 0.01;
  double last_array_s_ = 0.0;
};

void MocapNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  std::string bodies_file;
  if (!pnh.getParam("bodies_file", bodies_file)) {
    throw std::invalid_argument("MocapNodelet: parameter ~bodies_file (YAML list of bodies) is required");
  }
  const std::vector<BodyConfig> bodies = loadBodiesFile(bodies_file);  // throws naming the bad entry
  const std::string world_frame = pnh.param<std::string>("world_frame", "world");
  const double watchdog_rate_hz = pnh.param("watchdog_rate", 100.0);
  if (!(watchdog_rate_hz >= 1.0 && watchdog_rate_hz <= 1000.0)) {
    throw std::invalid_argument("MocapNodelet: watchdog_rate must be in [1, 1000] Hz, got " +
                                std::to_string(watchdog_rate_hz));
  }
  watchdog_period_s_ = 1.0 / watchdog_rate_hz;
  tracker_ = std::make_unique<MocapTracker>(bodies, loadBodyFilterConfig(pnh), world_frame);
  rejected_.assign(bodies.size(), 0);

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("mocap");
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    ros::NodeHandle body_nh(nh, bodies[i].name);
    odom_pubs_.push_back(body_nh.advertise<nav_msgs::Odometry>("odom", 20));
    updater_->add("mocap " + bodies[i].name, [this, i](diagnostic_updater::DiagnosticStatusWrapper& s) {
      tracker_->diagnose(i, ros::Time::now().toSec(), s);
    });
  }
  array_pub_ = nh.advertise<BodyArray>("mocap/bodies", 20);

  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  subs_.push_back(nh.subscribe<tf2_msgs::TFMessage>(
      "/tf", 100, [this](const tf2_msgs::TFMessage::ConstPtr& m) { onTf(m, false); }, ros::VoidConstPtr(), hints));
  subs_.push_back(nh.subscribe<tf2_msgs::TFMessage>(
      "/tf_static", 100, [this](const tf2_msgs::TFMessage::ConstPtr& m) { onTf(m, true); }, ros::VoidConstPtr(),
      hints));
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].pose_topic.empty()) continue;
    subs_.push_back(nh.subscribe<geometry_msgs::PoseStamped>(
        bodies[i].pose_topic, 20, [this, i](const geometry_msgs::PoseStamped::ConstPtr& m) { onPose(i, m); },
        ros::VoidConstPtr(), hints));
  }
  // Not a sampling timer: samples are processed on arrival. The watchdog only notices bodies that went
  // silent (stale), publishes the array while nothing arrives, and runs the diagnostics.
  watchdog_ = nh.createTimer(ros::Duration(watchdog_period_s_), &MocapNodelet::onWatchdog, this);
  NODELET_INFO("mocap: %zu bodies from %s, world frame '%s', stale after %.3f s", bodies.size(),
               bodies_file.c_str(), world_frame.c_str(), tracker_->body(0).filter.config().stale_after_s);
}

void MocapNodelet::onTf(const tf2_msgs::TFMessage::ConstPtr& msg, bool is_static) {
  const double now_s = ros::Time::now().toSec();
  const std::vector<std::size_t> updated = tracker_->addTransforms(*msg, now_s, is_static);
  if (updated.empty()) return;
  publishOdom(updated, now_s);
  publishArray(now_s);
}

void MocapNodelet::onPose(std::size_t body, const geometry_msgs::PoseStamped::ConstPtr& msg) {
  const double now_s = ros::Time::now().toSec();
  if (tracker_->addPose(body, *msg, now_s)) {
    publishOdom({body}, now_s);
    publishArray(now_s);
  } else if (stripSlash(msg->header.frame_id) != tracker_->worldFrame()) {
    NODELET_WARN_THROTTLE(5.0, "mocap %s: PoseStamped in frame '%s' ignored (expected '%s')",
                          tracker_->body(body).cfg.name.c_str(), msg->header.frame_id.c_str(),
                          tracker_->worldFrame().c_str());
  }
}

void MocapNodelet::publishOdom(const std::vector<std::size_t>& bodies, double now_s) {
  for (std::size_t i : bodies) odom_pubs_[i].publish(tracker_->odometry(i, now_s));
}

void MocapNodelet::publishArray(double now_s) {
  for (const auto& [i, usable] : tracker_->usabilityChanges(now_s)) {
    const auto& b = tracker_->body(i);
    if (usable) {
      NODELET_INFO("mocap %s: tracking", b.cfg.name.c_str());
    } else {
      NODELET_WARN("mocap %s: stale (newest sample %.3f s old)", b.cfg.name.c_str(), b.filter.age(now_s));
    }
  }
  array_pub_.publish(tracker_->array(now_s));
  last_array_s_ = now_s;
}

void MocapNodelet::onWatchdog(const ros::TimerEvent&) {
  const double now_s = ros::Time::now().toSec();
  std::vector<std::size_t> fixed;  // static bodies: re-stamped odom so their age stays zero
  for (std::size_t i = 0; i < tracker_->size(); ++i) {
    const auto& b = tracker_->body(i);
    if (b.is_static && b.filter.initialized()) fixed.push_back(i);
    const std::uint64_t rejected = b.counters.jump + b.counters.invalid + b.counters.frozen;
    if (rejected > rejected_[i]) {
      NODELET_WARN_THROTTLE(2.0,
                            "mocap %s: samples rejected so far: %lu jumps beyond the gate, %lu invalid, "
                            "%lu frozen (the same pose bit for bit)",
                            b.cfg.name.c_str(), static_cast<unsigned long>(b.counters.jump),
                            static_cast<unsigned long>(b.counters.invalid),
                            static_cast<unsigned long>(b.counters.frozen));
      rejected_[i] = rejected;
    }
    if (b.foreign_parent > 0 && !b.filter.initialized()) {
      NODELET_WARN_THROTTLE(10.0, "mocap %s: frame '%s' arrives with a parent other than '%s'; ignored",
                            b.cfg.name.c_str(), b.cfg.frame.c_str(), tracker_->worldFrame().c_str());
    }
  }
  publishOdom(fixed, now_s);
  if (now_s - last_array_s_ >= 0.5 * watchdog_period_s_ || !fixed.empty()) publishArray(now_s);
  updater_->update();
}

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::MocapNodelet, nodelet::Nodelet)
