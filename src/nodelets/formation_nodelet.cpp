// FormationNodelet (/formation, one per fleet, in the fleet's manager): the fleet's formations.
// Glue only: the target's and the drones' odometry -> core Formation (slot geometry, minimum-travel
// assignment, re-assignment on join/leave) -> each member's slot on /<drone>/formation/slot and the
// rviz markers /formation/markers. Services /formation/join and /formation/leave change membership
// while the others fly (scripts/fleet_manager.py's /fleet/join and /fleet/leave call them).
//
// /<drone>/formation/slot (nav_msgs/Odometry, frame world_frame): pose = where to fly now (the slot,
// or a point on the ring on the way round to it: Formation::referenceFor), orientation facing the
// target, twist = its velocity; child_frame_id "<formation>/slot<k>". A drone that left gets one
// message with child_frame_id "left" (its controller then drops the slot).
#include "pf_tracker/ros/formation_markers.hpp"
#include "pf_tracker/ros/formation_params.hpp"

#include "pf_tracker/FleetMembership.h"

#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2/LinearMath/Quaternion.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

namespace pf_tracker {

namespace {
constexpr double kMarkerPeriod_s = 0.1;  // rviz does not need the mocap rate
constexpr double kPositionStale_s = 0.5;  // a drone's odom older than this is not used [s]
}  // namespace

class FormationNodelet : public nodelet::Nodelet {
 private:
  struct Entry {
    std::unique_ptr<Formation> formation;
    ros::Subscriber target_sub;
    std::map<std::string, ros::Publisher> slot_pubs;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("world_frame", world_frame_, "world");
    std::vector<std::string> drones;
    pnh.getParam("drones", drones);  // every fleet drone (any may join)
    XmlRpc::XmlRpcValue list;
    if (!pnh.getParam("formations", list) || list.getType() != XmlRpc::XmlRpcValue::TypeArray || list.size() == 0) {
      throw std::invalid_argument("~formations must be a non-empty list (the fleet YAML's formations:)");
    }
    for (const std::string& d : drones) {
      odom_subs_.push_back(nh.subscribe<nav_msgs::Odometry>(
          "/" + d + "/odom", 5, [this, d](const nav_msgs::OdometryConstPtr& m) { onDroneOdom(d, m); }));
      slot_pubs_[d] = nh.advertise<nav_msgs::Odometry>("/" + d + "/formation/slot", 5);
    }
    for (int i = 0; i < list.size(); ++i) {
      const FormationConfig c = formation_params::load(list[i], "formations[" + std::to_string(i) + "]");
      for (const std::string& d : c.drones) {
        if (!slot_pubs_.count(d)) throw std::invalid_argument("formation " + c.name + " lists '" + d + "', not in ~drones");
      }
      auto e = std::make_unique<Entry>();
      e->formation = std::make_unique<Formation>(c);
      const std::size_t index = entries_.size();
      e->target_sub = nh.subscribe<nav_msgs::Odometry>(
          "/" + c.target + "/odom", 5, [this, index](const nav_msgs::OdometryConstPtr& m) { onTargetOdom(index, m); },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      entries_.push_back(std::move(e));
      NODELET_INFO("formation %s around %s: %zu drones, frame %s, %s", c.name.c_str(), c.target.c_str(),
                   c.drones.size(), toString(c.frame), c.even_spacing ? "evenly spaced" : "explicit slots");
    }
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("/formation/markers", 2);
    join_srv_ = nh.advertiseService("/formation/join", &FormationNodelet::onJoin, this);
    leave_srv_ = nh.advertiseService("/formation/leave", &FormationNodelet::onLeave, this);
  }

  void onDroneOdom(const std::string& drone, const nav_msgs::OdometryConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    const Eigen::Vector3d p(m->pose.pose.position.x, m->pose.pose.position.y, m->pose.pose.position.z);
    if (!p.allFinite()) {
      NODELET_WARN_THROTTLE(1.0, "formation: %s odom rejected: position not finite", drone.c_str());
      return;
    }
    positions_[drone] = p;
    position_stamps_[drone] = m->header.stamp;
  }

  void onTargetOdom(std::size_t index, const nav_msgs::OdometryConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    Formation& f = *entries_[index]->formation;
    const Eigen::Vector3d p(m->pose.pose.position.x, m->pose.pose.position.y, m->pose.pose.position.z);
    const Eigen::Vector3d v(m->twist.twist.linear.x, m->twist.twist.linear.y, m->twist.twist.linear.z);
    std::vector<Eigen::Vector3d> members;
    for (const std::string& d : f.members()) {
      // a position older than kPositionStale_s counts as unknown: the assignment waits for it and the
      // drone's reference is its slot (never a way round computed from where it was long ago)
      const auto it = positions_.find(d);
      const bool fresh = it != positions_.end() && (m->header.stamp - position_stamps_[d]).toSec() <= kPositionStale_s;
      members.push_back(fresh ? it->second : Eigen::Vector3d::Constant(std::nan("")));
    }
    try {
      if (f.update(p, v, m->header.stamp.toSec(), members)) {
        std::string who;
        for (std::size_t k = 0; k < f.members().size(); ++k) {
          who += (k ? ", " : "") + f.members()[k] + "->slot" + std::to_string(f.assignment()[k]);
        }
        NODELET_INFO("formation %s assigned (#%d): %s", f.config().name.c_str(), f.assignmentCount(), who.c_str());
      }
    } catch (const std::invalid_argument& e) {
      NODELET_WARN_THROTTLE(1.0, "formation %s: target odom rejected: %s", f.config().name.c_str(), e.what());
      return;  // no slot from bad data: the controllers' slots go stale and they hold with avoidance
    }
    if (!f.assigned()) return;
    for (std::size_t k = 0; k < f.members().size(); ++k) {
      const SlotState s = f.referenceFor(k, members[k]);  // the slot, or a ring point on the way round
      nav_msgs::Odometry out;
      out.header.stamp = m->header.stamp;
      out.header.frame_id = world_frame_;
      out.child_frame_id = f.config().name + "/slot" + std::to_string(s.index);
      out.pose.pose.position.x = s.position_W.x();
      out.pose.pose.position.y = s.position_W.y();
      out.pose.pose.position.z = s.position_W.z();
      tf2::Quaternion q;
      q.setRPY(0.0, 0.0, s.bearing_W_rad + M_PI);  // facing the target
      out.pose.pose.orientation.x = q.x();
      out.pose.pose.orientation.y = q.y();
      out.pose.pose.orientation.z = q.z();
      out.pose.pose.orientation.w = q.w();
      out.twist.twist.linear.x = s.velocity_W.x();
      out.twist.twist.linear.y = s.velocity_W.y();
      slot_pubs_[f.members()[k]].publish(out);
    }
    if ((m->header.stamp - last_markers_).toSec() >= kMarkerPeriod_s) {
      last_markers_ = m->header.stamp;
      publishMarkers(m->header.stamp);
    }
  }

  void publishMarkers(const ros::Time& stamp) {
    std::vector<const Formation*> formations;
    for (const auto& e : entries_) formations.push_back(e->formation.get());
    marker_pub_.publish(formation_markers::build(formations, positions_, world_frame_, stamp,
                                                 [this](const std::string& d) { return droneIndex(d); }));
  }

  std::size_t droneIndex(const std::string& name) const {
    std::size_t i = 0;
    for (const auto& kv : slot_pubs_) {  // same order as the fleet's sorted names
      if (kv.first == name) return i;
      ++i;
    }
    return 0;
  }

  /// The formation a request means: by name; else (join) the only one or the one listing the drone in
  /// the fleet YAML, (leave) the one the drone is in.
  Entry* find(const std::string& formation, const std::string& drone, bool leaving, std::string* why) {
    for (auto& e : entries_) {
      const FormationConfig& c = e->formation->config();
      const bool listed = std::find(c.drones.begin(), c.drones.end(), drone) != c.drones.end();
      if (!formation.empty() ? c.name == formation
                             : leaving ? e->formation->isMember(drone) : (entries_.size() == 1 || listed)) {
        return e.get();
      }
    }
    *why = !formation.empty() ? "no formation named '" + formation + "'"
                              : leaving ? drone + " is in no formation" : "no formation for " + drone + " (name one)";
    return nullptr;
  }

  bool onJoin(FleetMembership::Request& req, FleetMembership::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!slot_pubs_.count(req.drone)) {
      res.success = false;
      res.message = "join: '" + req.drone + "' is not a drone of this fleet";
      return true;
    }
    Entry* e = find(req.formation, req.drone, false, &res.message);
    if (!e) return true;
    try {
      e->formation->join(req.drone);
      res.success = true;
      res.message = req.drone + " joined " + e->formation->config().name + " (" +
                    std::to_string(e->formation->members().size()) + " drones; slots re-assigned)";
    } catch (const std::invalid_argument& ex) {
      res.success = false;
      res.message = ex.what();
    }
    NODELET_INFO("formation: %s", res.message.c_str());
    return true;
  }

  bool onLeave(FleetMembership::Request& req, FleetMembership::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    Entry* e = find(req.formation, req.drone, true, &res.message);
    if (!e) return true;
    try {
      e->formation->leave(req.drone);
      nav_msgs::Odometry left;
      left.header.stamp = ros::Time::now();
      left.header.frame_id = world_frame_;
      left.child_frame_id = "left";
      slot_pubs_[req.drone].publish(left);
      res.success = true;
      res.message = req.drone + " left " + e->formation->config().name + " (" +
                    std::to_string(e->formation->members().size()) + " drones; slots re-assigned)";
    } catch (const std::invalid_argument& ex) {
      res.success = false;
      res.message = ex.what();
    }
    NODELET_INFO("formation: %s", res.message.c_str());
    return true;
  }

  std::string world_frame_;
  std::mutex mutex_;  // the callbacks of a multi-threaded manager
  std::vector<std::unique_ptr<Entry>> entries_;
  std::map<std::string, ros::Publisher> slot_pubs_;
  std::vector<ros::Subscriber> odom_subs_;
  std::map<std::string, Eigen::Vector3d> positions_;
  std::map<std::string, ros::Time> position_stamps_;
  ros::Publisher marker_pub_;
  ros::ServiceServer join_srv_, leave_srv_;
  ros::Time last_markers_;
};

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::FormationNodelet, nodelet::Nodelet)
