// target_sim: moves simulated targets and moving obstacles along their configured trajectories
// (the `trajectory` of each body in ~bodies_file; math in the core, trajectory.hpp) and publishes
// /sim/<name>/truth (nav_msgs/Odometry, pose and twist in the world frame) at ~rate for mocap_sim.
// Service target_sim/control (pf_tracker/TargetControl): start, pause, reset one body or all.
// Interactive markers (server "target_sim"): drag a body in the horizontal plane with the mouse in
// rviz; it then stays where it was dropped until START or RESET returns it to its trajectory.
#include <interactive_markers/interactive_marker_server.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "pf_tracker/TargetControl.h"
#include "pf_tracker/core/mocap/body_config.hpp"
#include "pf_tracker/core/sim/trajectory.hpp"
#include "pf_tracker/core/util/validation.hpp"
#include "pf_tracker/ros/mocap_conversions.hpp"

namespace {

using namespace pf_tracker;
using visualization_msgs::InteractiveMarkerFeedback;

constexpr double kDragHold_s = 0.2;       // no drag update for this long: the dragged body stands still
constexpr double kMarkerPeriod_s = 0.1;   // how often markers follow the moving bodies [s]
constexpr double kTargetMarker_m = 0.15;  // marker diameter of a target [m]

Eigen::Quaterniond yawQ(double yaw) { return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())); }

class TargetSim {
 public:
  TargetSim(ros::NodeHandle& nh, ros::NodeHandle& pnh) : server_("target_sim") {
    std::string file;
    if (!pnh.getParam("bodies_file", file)) throw std::invalid_argument("target_sim: ~bodies_file is required");
    world_frame_ = pnh.param<std::string>("world_frame", "world");
    const double rate_hz = pnh.param("rate", 200.0);
    requireInRange("target_sim rate", rate_hz, 1.0, 2000.0);
    const bool autostart = pnh.param("autostart", true);
    ros::NodeHandle sim_nh(nh, "sim");
    for (const auto& cfg : loadBodiesFile(file)) {
      if (!cfg.trajectory.IsMap()) continue;  // drones and bodies without a trajectory are moved elsewhere
      if (cfg.role == BodyRole::kDrone) throw std::invalid_argument("target_sim: drone '" + cfg.name + "' has a trajectory");
      Body b;
      b.cfg = cfg;
      try {
        b.traj = makeTrajectory(cfg.trajectory);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("target_sim: body '" + cfg.name + "': " + e.what());
      }
      b.running = autostart;
      b.pub = ros::NodeHandle(sim_nh, cfg.name).advertise<nav_msgs::Odometry>("truth", 50);
      bodies_.push_back(std::move(b));
      addMarker(bodies_.size() - 1);
    }
    if (bodies_.empty()) ROS_WARN("target_sim: no body in %s has a trajectory; nothing to move", file.c_str());
    server_.applyChanges();
    service_ = nh.advertiseService("target_sim/control", &TargetSim::onControl, this);
    last_ = ros::Time::now();
    timer_ = nh.createTimer(ros::Duration(1.0 / rate_hz), &TargetSim::onTick, this);
    ROS_INFO("target_sim: %zu bodies at %.0f Hz, %s", bodies_.size(), rate_hz, autostart ? "running" : "paused");
  }

 private:
  struct Body {
    BodyConfig cfg;
    std::unique_ptr<Trajectory> traj;
    double tau_s = 0.0;  // trajectory time
    bool running = false, dragged = false;
    TrajectorySample drag;  // pose (and drag velocity) while dragged
    ros::Time last_drag;
    TrajectorySample now;   // newest published state
    ros::Publisher pub;
  };

  void addMarker(std::size_t i) {
    const Body& b = bodies_[i];
    visualization_msgs::InteractiveMarker im;
    im.header.frame_id = world_frame_;
    im.name = b.cfg.name;
    im.description = b.cfg.name + " (drag)";
    im.scale = 0.5;
    im.pose = toPoseMsg(b.traj->sample(0.0).position_W, Eigen::Quaterniond::Identity());
    visualization_msgs::Marker m;
    m.color.a = 0.8;
    const auto& d = b.cfg.dimensions;
    if (b.cfg.shape == "box") {
      m.type = visualization_msgs::Marker::CUBE;
      m.scale.x = d[0], m.scale.y = d[1], m.scale.z = d[2];
    } else if (b.cfg.shape == "cylinder") {
      m.type = visualization_msgs::Marker::CYLINDER;
      m.scale.x = m.scale.y = 2.0 * d[0], m.scale.z = d[1];
    } else {
      m.type = visualization_msgs::Marker::SPHERE;
      m.scale.x = m.scale.y = m.scale.z = b.cfg.shape == "sphere" ? 2.0 * d[0] : kTargetMarker_m;
    }
    const bool target = b.cfg.role == BodyRole::kTarget;
    m.color.r = target ? 0.1f : 0.9f, m.color.g = target ? 0.8f : 0.3f, m.color.b = 0.1f;
    visualization_msgs::InteractiveMarkerControl c;
    c.orientation.w = c.orientation.y = M_SQRT1_2;  // plane normal = world z
    c.interaction_mode = visualization_msgs::InteractiveMarkerControl::MOVE_PLANE;
    c.always_visible = true;
    c.markers.push_back(m);
    im.controls.push_back(c);
    server_.insert(im, [this, i](const InteractiveMarkerFeedback::ConstPtr& f) { onDrag(i, *f); });
  }

  void onDrag(std::size_t i, const InteractiveMarkerFeedback& f) {
    if (f.event_type != InteractiveMarkerFeedback::POSE_UPDATE) return;
    Body& b = bodies_[i];
    const ros::Time t = ros::Time::now();
    Eigen::Vector3d p = toEigen(f.pose.position);
    p.z() = b.now.position_W.z();  // dragging moves in the horizontal plane only
    if (!p.allFinite()) return;
    if (b.dragged && (t - b.last_drag).toSec() > 1e-3) {
      b.drag.velocity_W = (p - b.drag.position_W) / (t - b.last_drag).toSec();
    } else {
      b.drag = b.now;
      b.drag.velocity_W.setZero();
    }
    b.drag.position_W = p;
    b.drag.yaw_rate_radps = 0.0;
    b.dragged = true;
    b.last_drag = t;
  }

  bool onControl(TargetControl::Request& req, TargetControl::Response& res) {
    if (req.command > TargetControl::Request::RESET) {
      res.success = false;
      res.message = "unknown command " + std::to_string(req.command) + " (START=0, PAUSE=1, RESET=2)";
      return true;
    }
    int n = 0;
    for (Body& b : bodies_) {
      if (!req.name.empty() && req.name != b.cfg.name) continue;
      ++n;
      if (req.command == TargetControl::Request::START) b.running = true;
      if (req.command == TargetControl::Request::PAUSE) b.running = false;
      if (req.command == TargetControl::Request::RESET) b.tau_s = 0.0;
      if (req.command != TargetControl::Request::PAUSE) b.dragged = false;
    }
    static const char* const kNames[] = {"start", "pause", "reset"};
    res.success = n > 0;
    res.message = n > 0 ? std::string(kNames[req.command]) + ": " + std::to_string(n) + " bodies"
                        : "no simulated body named '" + req.name + "'";
    ROS_INFO("target_sim: %s", res.message.c_str());
    return true;
  }

  void onTick(const ros::TimerEvent&) {
    const ros::Time t = ros::Time::now();
    const double dt = std::max(0.0, (t - last_).toSec());
    last_ = t;
    const bool move_markers = (t - last_marker_).toSec() >= kMarkerPeriod_s;
    for (Body& b : bodies_) {
      if (b.dragged) {
        if ((t - b.last_drag).toSec() > kDragHold_s) b.drag.velocity_W.setZero();
        b.now = b.drag;
      } else {
        if (b.running) b.tau_s += dt;
        b.now = b.traj->sample(b.tau_s);
        if (!b.running) b.now.velocity_W.setZero(), b.now.yaw_rate_radps = 0.0;
      }
      nav_msgs::Odometry o;
      o.header.stamp = t;
      o.header.frame_id = world_frame_;
      o.child_frame_id = b.cfg.name;  // as the emulator's truth: pose and twist in the world frame
      o.pose.pose = toPoseMsg(b.now.position_W, yawQ(b.now.yaw_rad));
      o.twist.twist.linear.x = b.now.velocity_W.x();
      o.twist.twist.linear.y = b.now.velocity_W.y();
      o.twist.twist.linear.z = b.now.velocity_W.z();
      o.twist.twist.angular.z = b.now.yaw_rate_radps;
      b.pub.publish(o);
      if (move_markers && !b.dragged) server_.setPose(b.cfg.name, o.pose.pose);
    }
    if (move_markers) {
      server_.applyChanges();
      last_marker_ = t;
    }
  }

  interactive_markers::InteractiveMarkerServer server_;
  std::string world_frame_;
  std::vector<Body> bodies_;
  ros::ServiceServer service_;
  ros::Timer timer_;
  ros::Time last_, last_marker_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "target_sim");
  ros::NodeHandle nh, pnh("~");
  try {
    TargetSim sim(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("target_sim: %s", e.what());
    return 1;
  }
  return 0;
}
