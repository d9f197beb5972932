// ControllerNodelet: one per drone, in the drone's namespace. Glue only: messages -> ControllerCore
// -> cmd_vel / ardrone/{takeoff,land,reset} / controller/state. The control step runs in the
// callback of the message that completes a sample (obstacles, or own odom without a map): no timer
// sits on the mocap -> cmd_vel path. A slow watchdog timer only enforces holds and idle state output.
#include "pf_tracker/core/ardrone/navdata.hpp"
#include "pf_tracker/ros/controller_params.hpp"

#include "pf_tracker/ControllerState.h"
#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"
#include "pf_tracker/ObstacleArray.h"
#include "pf_tracker/SetMode.h"

#include <algorithm>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Float64.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>

#include <memory>

namespace pf_tracker {

namespace {
Eigen::Vector3d toEigen(const geometry_msgs::Point& p) { return {p.x, p.y, p.z}; }
Eigen::Vector3d toEigen(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
geometry_msgs::Vector3 toVector3(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x(); m.y = v.y(); m.z = v.z();
  return m;
}
}  // namespace

class ControllerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    drone_ = ros::names::clean(nh.getNamespace());
    if (!drone_.empty() && drone_[0] == '/') drone_.erase(0, 1);
    pnh.param<std::string>("world_frame", world_frame_, "world");
    double watchdog_hz = 20.0;
    pnh.param("watchdog_rate_hz", watchdog_hz, watchdog_hz);
    if (!(watchdog_hz > 0.0)) throw std::invalid_argument("~watchdog_rate_hz must be > 0");
    // With a known mocap rate the watchdog must see a 3-frame gap within a frame or so.
    watchdog_hz = std::max(watchdog_hz, 2.0 * controller_params::mocapRateHz(pnh));
    ControllerConfig config = controller_params::load(pnh);  // throws on a bad parameter
    config.name = drone_;  // the mocap body name of this drone: peers split the closing budget by name
    core_ = std::make_unique<ControllerCore>(config);

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    takeoff_pub_ = nh.advertise<std_msgs::Empty>("ardrone/takeoff", 1);
    land_pub_ = nh.advertise<std_msgs::Empty>("ardrone/land", 1);
    reset_pub_ = nh.advertise<std_msgs::Empty>("ardrone/reset", 1);
    state_pub_ = pnh.advertise<ControllerState>("state", 10);
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    own_sub_ = nh.subscribe("odom", 5, &ControllerNodelet::onOwnOdom, this, hints);
    target_sub_ = nh.subscribe("target/odom", 5, &ControllerNodelet::onTargetOdom, this, hints);
    obstacles_sub_ = nh.subscribe("obstacles", 5, &ControllerNodelet::onObstacles, this, hints);
    // the fleet's FormationNodelet: this drone's slot (absent when the drone is in no formation)
    slot_sub_ = nh.subscribe("formation/slot", 5, &ControllerNodelet::onSlot, this, hints);
    // navdata_extra: ardrone_autonomy's Navdata has no state bits (emergency); the driver publishes them here.
    navdata_sub_ = nh.subscribe("ardrone/navdata_extra", 5, &ControllerNodelet::onNavdata, this, hints);
    // ardrone/navdata: the optical-flow velocity, against which the mocap own state is cross-checked.
    velocity_sub_ = nh.subscribe("ardrone/navdata", 5, &ControllerNodelet::onNavdataVelocity, this, hints);
    // The firmware tilt limit (ControllerConfig::auto_tilt_limit): asked of the driver, used once read back.
    tilt_request_pub_ = nh.advertise<std_msgs::Float64>("ardrone/set_tilt_limit", 1);
    tilt_sub_ = nh.subscribe<std_msgs::Float64>("ardrone/tilt_limit", 1, [this](const std_msgs::Float64::ConstPtr& m) {
      core_->tiltLimitConfirmed(m->data);
    });
    mode_srv_ = pnh.advertiseService("set_mode", &ControllerNodelet::onSetMode, this);
    check_srv_ = pnh.advertiseService("check_mode", &ControllerNodelet::onCheckMode, this);

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<ControllerGainsConfig>>(reconfigure_mutex_, pnh);
    ControllerGainsConfig initial = controller_params::toGains(config);
    reconfigure_->updateConfig(initial);  // the YAML, not the .cfg defaults, is the starting point
    reconfigure_->setCallback([this](ControllerGainsConfig& g, uint32_t level) { onReconfigure(g, level); });
    watchdog_period_ = ros::Duration(1.0 / watchdog_hz);
    watchdog_ = nh.createTimer(watchdog_period_, &ControllerNodelet::onWatchdog, this);
    NODELET_INFO("controller for '%s': mapping %s (identify %s, trim %s), geofence [%.1f %.1f %.1f]..[%.1f %.1f %.1f]",
                 drone_.c_str(), toString(config.mapping.kind), config.mapping.identify ? "on" : "off",
                 (config.mapping.kind == MappingKind::Model ? config.mapping.trim_compensation : config.mapping.paper_trim) ? "on" : "off",
                 config.geofence.min_W.x(),
                 config.geofence.min_W.y(), config.geofence.min_W.z(), config.geofence.max_W.x(),
                 config.geofence.max_W.y(), config.geofence.max_W.z());
  }

  void onOwnOdom(const nav_msgs::OdometryConstPtr& msg) {
    DroneState s;
    s.position_W = toEigen(msg->pose.pose.position);
    s.velocity_W = toEigen(msg->twist.twist.linear);
    s.yaw_rad = tf2::getYaw(msg->pose.pose.orientation);
    core_->setOwnState(s, msg->header.stamp.toSec());
    if (!core_->config().require_obstacles) control(msg->header.stamp);
  }

  void onTargetOdom(const nav_msgs::OdometryConstPtr& msg) {
    TargetState t;
    t.position_W = toEigen(msg->pose.pose.position);
    t.velocity_W = toEigen(msg->twist.twist.linear);
    core_->setTarget(t, msg->header.stamp.toSec());
  }

  /// The formation slot: pose = slot position, twist = slot velocity; child_frame_id "left" = the drone
  /// left its formation (back to the standoff point).
  void onSlot(const nav_msgs::OdometryConstPtr& msg) {
    if (msg->child_frame_id == "left") {
      core_->clearSlot();
      NODELET_INFO("%s: left its formation (standoff point again)", drone_.c_str());
      return;
    }
    SlotReference slot;
    slot.position_W = toEigen(msg->pose.pose.position);
    slot.velocity_W = toEigen(msg->twist.twist.linear);
    if (!core_->hasSlot()) NODELET_INFO("%s: following formation slot %s", drone_.c_str(), msg->child_frame_id.c_str());
    core_->setSlot(slot, msg->header.stamp.toSec());
  }

  void onObstacles(const ObstacleArrayConstPtr& msg) {
    obstacles_.resize(msg->obstacles.size());
    for (std::size_t i = 0; i < msg->obstacles.size(); ++i) {
      const Obstacle& o = msg->obstacles[i];
      obstacles_[i].id = o.id;
      obstacles_[i].clearance_m = o.clearance_m;
      obstacles_[i].normal_W = toEigen(o.normal);
      obstacles_[i].nearest_point_W = toEigen(o.nearest_point);
      obstacles_[i].velocity_W = toEigen(o.velocity);
      obstacles_[i].kind = o.kind == Obstacle::DRONE  ? ObstacleKind::Drone
                           : o.kind == Obstacle::BODY ? ObstacleKind::Body
                                                      : ObstacleKind::Static;
      obstacles_[i].center_W = toEigen(o.center);
    }
    core_->setObstacles(obstacles_, msg->header.stamp.toSec());
    if (msg->waypoint_valid) {
      try {
        core_->setWaypoint(toEigen(msg->waypoint), msg->waypoint_direct, msg->header.stamp.toSec());
      } catch (const std::invalid_argument& e) {
        NODELET_WARN_THROTTLE(1.0, "%s: waypoint rejected: %s", drone_.c_str(), e.what());
      }
    }
    if (core_->config().require_obstacles) control(msg->header.stamp);
  }

  void onNavdata(const NavdataExtraConstPtr& msg) {
    const bool emergency = ardrone::stateHas(msg->drone_state, ardrone::kStateEmergency);
    core_->setNavdata(msg->batteryPercent, flightStateFromNavdata(static_cast<int>(msg->state), emergency),
                      ros::Time::now().toSec());
  }

  void onNavdataVelocity(const NavdataConstPtr& msg) {
    // mm/s, body frame (x forward, y left), as ardrone_autonomy
    core_->setNavdataVelocity(Eigen::Vector2d(msg->vx, msg->vy) / 1000.0, ros::Time::now().toSec());
  }

  /// ~check_mode: would ~set_mode accept this request now? Changes nothing (the fleet asks first).
  bool onCheckMode(SetMode::Request& req, SetMode::Response& res) {
    const std::optional<ModeRequest> r = parseModeRequest(req.mode);
    if (!r) {
      res.success = false;
      res.message = "unknown mode '" + req.mode + "' (TAKEOFF, HOVER, TRACK, LAND, EMERGENCY, RESET)";
      return true;
    }
    const Transition t = core_->check(*r, ros::Time::now().toSec());
    res.success = t.accepted;
    res.message = t.reason;
    return true;
  }

  bool onSetMode(SetMode::Request& req, SetMode::Response& res) {
    const std::optional<ModeRequest> r = parseModeRequest(req.mode);
    if (!r) {
      res.success = false;
      res.message = "unknown mode '" + req.mode + "' (TAKEOFF, HOVER, TRACK, LAND, EMERGENCY, RESET)";
      return true;
    }
    const Transition t = core_->request(*r, ros::Time::now().toSec());
    res.success = t.accepted;
    res.message = t.reason;
    if (t.accepted) {
      NODELET_INFO("%s: %s -> %s (%s)", drone_.c_str(), toString(t.from), toString(t.to), t.reason.c_str());
    } else {
      NODELET_WARN("%s: %s", drone_.c_str(), t.reason.c_str());
    }
    act(t.action);
    control(ros::Time::now(), /*compute=*/false);
    return true;
  }

  void onReconfigure(ControllerGainsConfig& g, uint32_t /*level*/) {
    FieldConfig f = core_->config().field;
    MappingConfig m = core_->config().mapping;
    try {
      controller_params::applyGains(g, f, m);
      core_->reconfigure(f, m);
    } catch (const std::invalid_argument& e) {
      NODELET_ERROR("%s: gains rejected, keeping the old ones: %s", drone_.c_str(), e.what());
      g = controller_params::toGains(core_->config());
    }
  }

  void onWatchdog(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    if (now - last_step_ > watchdog_period_) control(now, /*compute=*/false);
  }

  /// Runs one step; compute=false (watchdog, service) publishes only holds (zero) and the state.
  void control(const ros::Time& stamp, bool compute = true) {
    const ros::Time now = ros::Time::now();
    const ControlStep s = core_->step(now.toSec(), compute);
    if (s.transition.changed) {
      NODELET_INFO("%s: %s -> %s (%s)", drone_.c_str(), toString(s.transition.from), toString(s.transition.to),
                   s.transition.reason.c_str());
    }
    act(s.transition.action);
    if (std::isfinite(s.tilt_limit_request_rad)) {
      NODELET_INFO("%s: identified airframe wants the firmware tilt limit %.3f rad (now %.3f): asking the driver, "
                   "holding meanwhile", drone_.c_str(), s.tilt_limit_request_rad, s.tilt_limit_rad);
      std_msgs::Float64 m;
      m.data = s.tilt_limit_request_rad;
      tilt_request_pub_.publish(m);
    }
    if (s.computed || !s.hold_reason.empty()) {
      boost::shared_ptr<geometry_msgs::Twist> cmd(new geometry_msgs::Twist);
      cmd->linear.x = s.mapping.command.linear_x;
      cmd->linear.y = s.mapping.command.linear_y;
      cmd->linear.z = s.mapping.command.linear_z;
      cmd->angular.z = s.mapping.command.angular_z;
      // log when the cause changes (the reason's text without its changing numbers in parentheses)
      const std::string cause = s.hold_reason.substr(0, s.hold_reason.find(" ("));
      const bool flying = s.mode == MissionMode::Hover || s.mode == MissionMode::Track;
      if (cause != last_hold_cause_ && !cause.empty() && flying) {
        NODELET_WARN("%s: own hover: %s", drone_.c_str(), s.hold_reason.c_str());
      }
      const std::string degraded = s.degraded_reason.substr(0, s.degraded_reason.find(" ("));
      if (degraded != last_degraded_cause_ && !degraded.empty()) {
        NODELET_WARN("%s: holding with avoidance: %s", drone_.c_str(), s.degraded_reason.c_str());
      }
      last_degraded_cause_ = degraded;
      if (s.computed && s.safety.status == SafetyStatus::Infeasible) {
        NODELET_WARN_THROTTLE(1.0, "%s: safety infeasible (worst %s at %.2f m, violation %.2f m/s)", drone_.c_str(),
                              s.safety.worst_id.c_str(), s.safety.worst_distance_m, s.safety.relaxation_mps);
      }
      cmd_pub_.publish(cmd);
      last_hold_cause_ = cause;
      publishState(s, *cmd, stamp);
      last_step_ = now;
    } else if ((now - last_state_).toSec() >= 0.5) {
      publishState(s, geometry_msgs::Twist(), stamp);
    }
  }

  void act(DriverAction a) {
    if (a == DriverAction::Takeoff) takeoff_pub_.publish(std_msgs::Empty());
    if (a == DriverAction::Land) land_pub_.publish(std_msgs::Empty());
    if (a == DriverAction::Reset) reset_pub_.publish(std_msgs::Empty());
  }

  void publishState(const ControlStep& s, const geometry_msgs::Twist& cmd, const ros::Time& stamp) {
    boost::shared_ptr<ControllerState> m(new ControllerState);
    m->header.stamp = stamp;
    m->header.frame_id = world_frame_;
    m->drone = drone_;
    m->mode = static_cast<uint8_t>(s.mode);
    m->mode_name = toString(s.mode);
    m->mapping = toString(core_->config().mapping.kind);
    m->own_state_ok = s.own_state_ok;
    m->target_ok = s.target_ok;
    m->hold_reason = s.hold_reason;
    m->last_refusal = core_->lastRefusal();
    m->battery_percent = static_cast<float>(s.battery_percent);
    m->link_state = s.navdata_ok ? "OK" : "NO_NAVDATA";
    m->goal.x = s.field.goal_W.x(); m->goal.y = s.field.goal_W.y(); m->goal.z = s.field.goal_W.z();
    m->navigation_goal.x = s.navigation_goal_W.x();
    m->navigation_goal.y = s.navigation_goal_W.y();
    m->navigation_goal.z = s.navigation_goal_W.z();
    m->position_error = toVector3(s.field.error_W);
    m->yaw_error_rad = s.field.yaw_error_rad;
    m->v_attractive = toVector3(s.field.v_attractive_W);
    m->v_repulsive = toVector3(s.field.v_repulsive_W + s.field.v_escape_W);
    m->v_desired = toVector3(s.v_desired_W);
    m->v_command = toVector3(s.field.v_command_W);
    m->degraded_reason = s.degraded_reason;
    m->failsafe = core_->failsafe(s);
    if (s.computed) {
      m->safety_status = toString(s.safety.status);
      m->safety_worst = s.safety.worst_id;
      m->safety_worst_distance_m = s.safety.worst_distance_m;
      m->safety_min_distance_m = s.safety.min_distance_m;
      m->safety_relaxation_mps = s.safety.relaxation_mps;
      m->safety_measured_violation = s.safety.measured_violation;
      m->safety_horizontal_decel_mps2 = s.safety.horizontal_decel_mps2;
      m->field_lambda1_per_s = s.field_lambda1_per_s;
      m->field_approach_accel_mps2 = s.field_approach_accel_mps2;
    }
    {
      const MappingConfig& mc = core_->config().mapping;
      const MappingModel& model = s.mapping.model;
      const PlantEstimate& e = s.mapping.estimate;
      m->model_identified = s.computed && model.identified;
      m->model_drag_per_s = s.computed ? model.drag_per_s : mc.drag_per_s;
      m->model_thrust_speed_mps = s.computed ? model.thrust_speed_mps : mc.thrust_speed_mps;
      m->model_latency_s = s.computed ? model.latency_s : mc.prediction_horizon_s;
      // What the firmware's tilt limit would have to be for this airframe to accelerate at full tilt
      // like the nominal one at the default limit (0.21 rad), whatever limit it flies with now (the
      // authority of the model in use, 1 until identified).
      const double authority = s.computed ? model.drag_per_s * model.thrust_speed_mps / (mc.drag_per_s * mc.thrust_speed_mps) : 1.0;
      m->recommended_euler_angle_max = tiltLimitForNominalAuthority(DroneLimits().euler_angle_max_rad, authority);
      m->euler_angle_max = s.tilt_limit_rad;
      m->trim_bias.x = model.bias_mps2_W.x();
      m->trim_bias.y = model.bias_mps2_W.y();
      m->predicted_yaw_rad = model.predicted_yaw_rad;
      m->ident_enabled = mc.identify;
      if (s.computed) last_estimate_ = e;  // between computed steps: the last one
      m->ident_valid = last_estimate_.valid;
      m->ident_drag_per_s = last_estimate_.drag_per_s;
      m->ident_thrust_speed_mps = last_estimate_.thrust_speed_mps;
      m->ident_delay_s = last_estimate_.delay_s;
      m->ident_confidence = last_estimate_.confidence;
      m->ident_excitation = last_estimate_.excitation;
      m->ident_updates = static_cast<uint32_t>(last_estimate_.updates);
      m->identifying = s.identifying;
      m->identification_done = s.identification_done;
    }
    m->nearest_clearance_m = s.field.nearest_clearance_m;
    m->cmd_vel = cmd;
    state_pub_.publish(m);
    last_state_ = ros::Time::now();
  }

  std::unique_ptr<ControllerCore> core_;
  PlantEstimate last_estimate_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<ControllerGainsConfig>> reconfigure_;
  std::vector<ObstacleSample> obstacles_;
  std::string drone_, world_frame_, last_hold_cause_, last_degraded_cause_;
  ros::Publisher cmd_pub_, takeoff_pub_, land_pub_, reset_pub_, state_pub_, tilt_request_pub_;
  ros::Subscriber own_sub_, target_sub_, obstacles_sub_, navdata_sub_, velocity_sub_, slot_sub_, tilt_sub_;
  ros::ServiceServer mode_srv_, check_srv_;
  ros::Timer watchdog_;
  ros::Time last_step_, last_state_;
  ros::Duration watchdog_period_;
};

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::ControllerNodelet, nodelet::Nodelet)
