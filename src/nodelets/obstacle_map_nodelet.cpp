// ObstacleMapNodelet: the obstacle map (pf_tracker::ObstacleMap) for a fleet of drones.
// Event-driven on the control path: each time /<drone>/odom arrives, that drone's nearest obstacles are
// queried at the odom pose and published on /<drone>/obstacles with the odom's stamp (no timer, no
// extra latency). Moving bodies come from the mocap body array; services add/move/remove obstacles and
// load another octomap at run time; the map is published (latched) for rviz.
#include "pf_tracker/AddObstacle.h"
#include "pf_tracker/BodyArray.h"
#include "pf_tracker/ControllerState.h"
#include "pf_tracker/LoadMap.h"
#include "pf_tracker/MoveObstacle.h"
#include "pf_tracker/ObstacleArray.h"
#include "pf_tracker/RemoveObstacle.h"
#include "pf_tracker/core/map/navigation_planner.hpp"
#include "pf_tracker/core/util/validation.hpp"
#include "pf_tracker/ros/obstacle_map_conversions.hpp"

#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <map>
#include <mutex>
#include <stdexcept>

namespace pf_tracker {

class ObstacleMapNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string config_file, bodies_topic;
    pnh.param<std::string>("config_file", config_file, "");
    pnh.param<std::string>("world_frame", world_frame_, "world");
    pnh.param<std::string>("bodies_topic", bodies_topic, "bodies");
    pnh.param("hull_radius_m", hull_radius_m_, 0.3);
    pnh.param("max_obstacle_extent_m", max_obstacle_extent_m_, 30.0);  // add/move refuse larger obstacles
    pnh.param("influence_radius_m", influence_radius_m_, 1.5);
    pnh.param("drone_body_radius_m", drone_body_radius_m_, 0.3);
    pnh.param("target_body_radius_m", target_body_radius_m_, 0.25);
    pnh.param("avoid_targets", avoid_targets_, true);
    requirePositive("~hull_radius_m", hull_radius_m_);
    requirePositive("~max_obstacle_extent_m", max_obstacle_extent_m_);
    requirePositive("~influence_radius_m", influence_radius_m_);
    requirePositive("~drone_body_radius_m", drone_body_radius_m_);
    requirePositive("~target_body_radius_m", target_body_radius_m_);
    std::vector<std::string> drones;
    if (!pnh.getParam("drones", drones) || drones.empty()) {
      throw std::invalid_argument("ObstacleMapNodelet: ~drones must be a non-empty list of drone names");
    }
    // A missing or unreadable file throws here (naming the file): the nodelet does not start on an empty map.
    map_ = config_file.empty() ? ObstacleMap() : ObstacleMap::fromConfig(loadMapConfig(config_file));
    if (config_file.empty()) NODELET_WARN("~config_file not set: starting with an empty map");

    // Each drone's own target (parallel to ~drones, "" for none): every target is an obstacle for
    // every drone except the one tracking it (that one keeps its standoff and keep-out instead).
    std::vector<std::string> targets;
    pnh.getParam("drone_targets", targets);
    if (!targets.empty() && targets.size() != drones.size()) {
      throw std::invalid_argument("ObstacleMapNodelet: ~drone_targets must have one entry per ~drones entry");
    }
    for (std::size_t i = 0; i < drones.size(); ++i) {
      Drone drone{drones[i], targets.empty() ? "" : targets[i],
                  nh.advertise<ObstacleArray>(ros::names::append(drones[i], "obstacles"), 5), {}};
      drones_.push_back(drone);
    }
    for (std::size_t i = 0; i < drones_.size(); ++i) {
      drones_[i].odom_sub = nh.subscribe<nav_msgs::Odometry>(
          ros::names::append(drones_[i].name, "odom"), 5,
          boost::function<void(const nav_msgs::OdometryConstPtr&)>(
              [this, i](const nav_msgs::OdometryConstPtr& m) { onOdom(drones_[i], *m); }),
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    }
    bodies_sub_ = nh.subscribe(bodies_topic, 5, &ObstacleMapNodelet::onBodies, this);
    startNavigation(nh, pnh);
    markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("map_markers", 1, true);
    services_ = {pnh.advertiseService("add_obstacle", &ObstacleMapNodelet::onAdd, this),
                 pnh.advertiseService("move_obstacle", &ObstacleMapNodelet::onMove, this),
                 pnh.advertiseService("remove_obstacle", &ObstacleMapNodelet::onRemove, this),
                 pnh.advertiseService("load_map", &ObstacleMapNodelet::onLoad, this)};
    publishMarkers();
    NODELET_INFO("obstacle map: %zu octomap layer(s), %zu primitive(s), %zu drone(s)", map_.layers().size(),
                 map_.primitives().size(), drones_.size());
  }

  struct Drone {
    std::string name;
    std::string target;  // body it tracks: not an obstacle for this drone
    ros::Publisher pub;
    ros::Subscriber odom_sub;
  };

  /// The navigation function (doc/readme/safety.md): planned in the planner's own thread toward each
  /// tracking drone's goal (from its controller/state), the carrot handed out with the obstacles.
  void startNavigation(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    bool enabled = true;
    pnh.param("navigation/enabled", enabled, true);
    if (!enabled) return;
    NavigationConfig nc;
    nc.min_W = Eigen::Vector2d(-10.0, -10.0);  // a 20 m x 20 m slab at 0.1 m unless told otherwise
    nc.max_W = Eigen::Vector2d(10.0, 10.0);
    std::vector<double> lo, hi;
    if (pnh.getParam("navigation/min", lo)) {
      if (lo.size() < 2) throw std::invalid_argument("~navigation/min must be [x, y]");
      nc.min_W = Eigen::Vector2d(lo[0], lo[1]);
    }
    if (pnh.getParam("navigation/max", hi)) {
      if (hi.size() < 2) throw std::invalid_argument("~navigation/max must be [x, y]");
      nc.max_W = Eigen::Vector2d(hi[0], hi[1]);
    }
    pnh.param("navigation/resolution_m", nc.resolution_m, nc.resolution_m);
    nc.required_clearance_m = hull_radius_m_ + 0.5;  // hull + the safety filter's map margin
    pnh.param("navigation/required_clearance_m", nc.required_clearance_m, nc.required_clearance_m);
    double rate_hz = 3.0;
    pnh.param("navigation/rate_hz", rate_hz, rate_hz);
    // Static map only (octomap layers, still primitives): bodies move, the filter handles them.
    auto clearance = [this](const Eigen::Vector2d& p, double z) {
      constexpr double kProbe_m = 0.05, kFar_m = 3.0;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(p.x(), p.y(), z);
      double c = kFar_m;
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& o : map_.query(T, Shape::sphere(kProbe_m), kFar_m, "")) {
        if (o.source == ObstacleInfo::Source::Body) continue;
        if (o.source == ObstacleInfo::Source::Primitive && o.velocity_W.squaredNorm() > 0.0) continue;
        c = std::min(c, o.clearance_m + kProbe_m);
      }
      return c;
    };
    planner_ = std::make_unique<NavigationPlanner>(nc, clearance, rate_hz);  // throws on a bad value
    for (std::size_t i = 0; i < drones_.size(); ++i) {
      state_subs_.push_back(nh.subscribe<ControllerState>(
          ros::names::append(drones_[i].name, "controller/state"), 5,
          boost::function<void(const ControllerStateConstPtr&)>([this, i](const ControllerStateConstPtr& m) {
            const std::string& name = drones_[i].name;
            if (m->mode == ControllerState::TRACK && m->hold_reason.empty() && m->degraded_reason.empty()) {
              planner_->setGoal(name, Eigen::Vector3d(m->navigation_goal.x, m->navigation_goal.y, m->navigation_goal.z),
                                lastPosition(name));
            } else {
              planner_->clearGoal(name);
            }
          })));
    }
  }

  Eigen::Vector3d lastPosition(const std::string& drone) {
    std::lock_guard<std::mutex> lock(position_mutex_);
    auto it = positions_.find(drone);
    return it == positions_.end() ? Eigen::Vector3d::Zero() : it->second;
  }

  void onOdom(const Drone& drone, const nav_msgs::Odometry& odom) {
    ObstacleArray out;
    try {
      const Eigen::Isometry3d T_W_D = toIsometry(odom.pose.pose, drone.name + "/odom pose");
      std::lock_guard<std::mutex> lock(mutex_);
      const std::string own_target = drone.target.empty() ? "" : "body:" + drone.target;
      for (const auto& o : map_.query(T_W_D, Shape::sphere(hull_radius_m_), influence_radius_m_, drone.name)) {
        if (!own_target.empty() && o.id == own_target) continue;
        Obstacle m = toMsg(o);
        if (o.source == ObstacleInfo::Source::Body) {
          const std::string body = o.id.substr(5);  // "body:<name>"
          const auto role = body_roles_.find(body);
          const bool is_drone = role != body_roles_.end() && role->second == BodyState::ROLE_DRONE;
          m.kind = is_drone ? Obstacle::DRONE : Obstacle::BODY;
          const auto b = map_.bodies().find(body);
          if (is_drone && b != map_.bodies().end()) toMsg(Eigen::Vector3d(b->second.T_W_B.translation()), &m.center);
        } else if (o.source == ObstacleInfo::Source::Primitive && o.velocity_W.squaredNorm() > 0.0) {
          m.kind = Obstacle::BODY;
        } else {
          m.kind = Obstacle::STATIC;
        }
        out.obstacles.push_back(m);
      }
    } catch (const std::invalid_argument& e) {
      ++rejected_odom_;  // nothing is published: the controller must not act on an invalid pose
      NODELET_WARN_THROTTLE(1.0, "odom rejected (%zu so far): %s", rejected_odom_, e.what());
      return;
    }
    if (!odom.header.frame_id.empty() && odom.header.frame_id != world_frame_) {
      NODELET_WARN_THROTTLE(5.0, "%s/odom is in frame '%s', expected '%s'", drone.name.c_str(),
                            odom.header.frame_id.c_str(), world_frame_.c_str());
    }
    out.header.stamp = odom.header.stamp;
    out.header.frame_id = world_frame_;
    out.drone = drone.name;
    out.influence_radius_m = influence_radius_m_;
    const Eigen::Vector3d p(odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z);
    {
      std::lock_guard<std::mutex> lock(position_mutex_);  // also for the add/move plausibility check
      positions_[drone.name] = p;
    }
    if (planner_) {
      const NavigationWaypoint w = planner_->waypoint(drone.name, p);
      out.waypoint_valid = w.valid;
      out.waypoint_direct = w.direct;
      out.waypoint.x = w.carrot_W.x();
      out.waypoint.y = w.carrot_W.y();
      out.waypoint.z = p.z();
    }
    drone.pub.publish(out);
  }

  void onBodies(const BodyArray& msg) {
    std::vector<MovingBody> bodies;
    std::map<std::string, uint8_t> roles;
    for (const auto& b : msg.bodies) {
      roles[b.name] = b.role;
      if (b.role == BodyState::ROLE_TARGET && !avoid_targets_) continue;
      try {
        bodies.push_back(toMovingBody(b, drone_body_radius_m_, target_body_radius_m_));
      } catch (const std::invalid_argument& e) {
        NODELET_WARN_THROTTLE(1.0, "mocap body ignored: %s", e.what());
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    map_.setBodies(bodies);
    body_roles_ = std::move(roles);
  }

  std::map<std::string, Eigen::Vector3d> dronePositions() {
    std::lock_guard<std::mutex> lock(position_mutex_);
    return positions_;
  }

  bool onAdd(AddObstacle::Request& req, AddObstacle::Response& res) {
    return change(res, [&] {
      PrimitiveObstacle p;
      p.id = req.id;
      p.shape = Shape::fromName(req.shape, req.dimensions, "shape");
      p.T_W_O = toIsometry(req.pose, "pose");
      p.velocity_W = Eigen::Vector3d(req.velocity.x, req.velocity.y, req.velocity.z);
      checkPrimitivePlausible(p, dronePositions(), hull_radius_m_, max_obstacle_extent_m_);
      map_.addPrimitive(p);
      return "added " + p.id;
    });
  }

  bool onMove(MoveObstacle::Request& req, MoveObstacle::Response& res) {
    return change(res, [&] {
      const auto it = map_.primitives().find(req.id);
      if (it != map_.primitives().end()) {  // an unknown id is movePrimitive's error to name
        PrimitiveObstacle moved = it->second;
        moved.T_W_O = toIsometry(req.pose, "pose");
        checkPrimitivePlausible(moved, dronePositions(), hull_radius_m_, max_obstacle_extent_m_);
      }
      map_.movePrimitive(req.id, toIsometry(req.pose, "pose"),
                         Eigen::Vector3d(req.velocity.x, req.velocity.y, req.velocity.z));
      return "moved " + req.id;
    });
  }

  bool onRemove(RemoveObstacle::Request& req, RemoveObstacle::Response& res) {
    return change(res, [&] {
      const std::string prefix = "octomap:";
      const bool removed = req.id.rfind(prefix, 0) == 0 ? map_.removeLayer(req.id.substr(prefix.size()))
                                                         : map_.removePrimitive(req.id);
      if (!removed) throw std::out_of_range("no obstacle or layer with id '" + req.id + "'");
      return "removed " + req.id;
    });
  }

  bool onLoad(LoadMap::Request& req, LoadMap::Response& res) {
    return change(res, [&] {
      std::string name = req.name;
      if (name.empty()) {
        const std::string base = req.file.substr(req.file.find_last_of('/') + 1);
        name = base.substr(0, base.find_last_of('.'));
      }
      map_.loadOctomap(req.file, name, toIsometry(req.pose, "pose"));
      return "loaded " + req.file + " as layer '" + name + "'";
    });
  }

  // Applies one change under the lock; a failure is answered (success=false, message naming the
  // cause) instead of thrown, so that one bad request cannot take down the manager.
  template <typename Response, typename F>
  bool change(Response& res, F&& f) {
    try {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        res.message = f();
      }
      res.success = true;
      if (planner_) planner_->mapChanged();
      publishMarkers();
      NODELET_INFO("%s", res.message.c_str());
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
      NODELET_WARN("obstacle map change refused: %s", e.what());
    }
    return true;
  }

  void publishMarkers() {
    std::lock_guard<std::mutex> lock(mutex_);
    markers_pub_.publish(mapMarkers(map_, world_frame_, ros::Time::now()));
  }

  std::mutex mutex_;
  ObstacleMap map_;
  std::vector<Drone> drones_;
  std::string world_frame_;
  double hull_radius_m_ = 0.3, influence_radius_m_ = 1.5, drone_body_radius_m_ = 0.3, max_obstacle_extent_m_ = 30.0;
  double target_body_radius_m_ = 0.25;
  bool avoid_targets_ = true;
  std::map<std::string, uint8_t> body_roles_;  // mocap body name -> BodyState role (under mutex_)
  std::vector<ros::Subscriber> state_subs_;
  std::mutex position_mutex_;
  std::map<std::string, Eigen::Vector3d> positions_;  // last odom position per drone (under position_mutex_)
  // Declared last: destroyed (thread joined) first, before the map its clearance callback reads.
  std::unique_ptr<NavigationPlanner> planner_;
  std::size_t rejected_odom_ = 0;
  ros::Subscriber bodies_sub_;
  ros::Publisher markers_pub_;
  std::vector<ros::ServiceServer> services_;
};

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::ObstacleMapNodelet, nodelet::Nodelet)
