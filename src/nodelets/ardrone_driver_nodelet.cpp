#include "pf_tracker/ros/ardrone_driver_nodelet.hpp"

#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Odometry.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/Imu.h>
#include <tf2/LinearMath/Quaternion.h>

#include <cmath>
#include <stdexcept>

#include "pf_tracker/ros/ardrone_conversions.hpp"

namespace pf_tracker {

namespace {
// ardrone_autonomy reads its parameters as numbers: `outdoor: 1` is a boolean there. Accepts a bool,
// 0/1 as int or double, or "true"/"false"; anything else throws naming the parameter.
bool boolParam(ros::NodeHandle& pnh, const std::string& name, bool fallback) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return fallback;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return static_cast<bool>(v);
    case XmlRpc::XmlRpcValue::TypeInt: {
      const int i = static_cast<int>(v);
      if (i == 0 || i == 1) return i == 1;
      break;
    }
    case XmlRpc::XmlRpcValue::TypeDouble: {
      const double d = static_cast<double>(v);
      if (d == 0.0 || d == 1.0) return d == 1.0;
      break;
    }
    case XmlRpc::XmlRpcValue::TypeString: {
      const std::string s = static_cast<std::string>(v);
      if (s == "true" || s == "True" || s == "TRUE" || s == "1") return true;
      if (s == "false" || s == "False" || s == "FALSE" || s == "0") return false;
      break;
    }
    default: break;
  }
  throw std::invalid_argument("parameter " + name + " must be a boolean (true/false or 0/1), got " + v.toXml());
}

// A number given as int or double (YAML `looprate: 50` is an int).
double numberParam(ros::NodeHandle& pnh, const std::string& name, double fallback) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return fallback;
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeBoolean) return static_cast<bool>(v) ? 1.0 : 0.0;
  throw std::invalid_argument("parameter " + name + " must be a number, got " + v.toXml());
}

template <class T>
T param(ros::NodeHandle& pnh, const std::string& name, const T& fallback) {
  T v;
  pnh.param<T>(name, v, fallback);
  return v;
}

std::string resolveFrame(std::string prefix, const std::string& frame) {
  while (!prefix.empty() && prefix.front() == '/') prefix.erase(prefix.begin());
  return prefix.empty() ? frame : prefix + "/" + frame;
}

geometry_msgs::TransformStamped transform(const std::string& parent, const std::string& child, double x,
                                          double y, double z, double roll, double pitch, double yaw,
                                          const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = x;
  t.transform.translation.y = y;
  t.transform.translation.z = z;
  tf2::Quaternion q;
  q.setRPY(roll, pitch, yaw);
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  return t;
}
}  // namespace

ArdroneDriverNodelet::~ArdroneDriverNodelet() {
  if (link_) link_->stop();  // join the I/O thread before the publishers go away
}

void ArdroneDriverNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();

  ardrone::ArdroneLinkConfig cfg;
  cfg.drone_ip = param<std::string>(pnh, "drone_ip", cfg.drone_ip);
  // ardrone_autonomy: looprate is the ROS publish loop (navdata when realtime_navdata is false,
  // the camera TF at looprate / 5); the AT commands have their own rate.
  const double looprate_hz = numberParam(pnh, "looprate", 50.0);
  if (!(looprate_hz >= 1.0 && looprate_hz <= 1000.0)) {
    throw std::invalid_argument("looprate must be in [1, 1000] Hz, got " + std::to_string(looprate_hz));
  }
  const double command_rate_hz = numberParam(pnh, "command_rate", 50.0);
  if (!(command_rate_hz >= 1.0 / 0.03 && command_rate_hz <= 1000.0)) {
    throw std::invalid_argument("command_rate must be in [33.4, 1000] Hz (commands every <= 30 ms), got " +
                                std::to_string(command_rate_hz));
  }
  cfg.command_period_s = 1.0 / command_rate_hz;
  realtime_navdata_ = boolParam(pnh, "realtime_navdata", false);
  cfg.euler_angle_max_rad = numberParam(pnh, "euler_angle_max", cfg.euler_angle_max_rad);
  cfg.control_vz_max_mmps = numberParam(pnh, "control_vz_max", cfg.control_vz_max_mmps);
  cfg.control_yaw_radps = numberParam(pnh, "control_yaw", cfg.control_yaw_radps);
  cfg.altitude_max_mm = numberParam(pnh, "altitude_max", cfg.altitude_max_mm);
  cfg.outdoor = boolParam(pnh, "outdoor", cfg.outdoor);
  cfg.flight_without_shell = boolParam(pnh, "flight_without_shell", cfg.flight_without_shell);
  cfg.navdata_demo = boolParam(pnh, "navdata_demo", cfg.navdata_demo);
  cfg.cmd_vel_timeout_s = numberParam(pnh, "cmd_vel_timeout", cfg.cmd_vel_timeout_s);
  cfg.navdata_timeout_s = numberParam(pnh, "navdata_timeout", cfg.navdata_timeout_s);
  // Frames as ardrone_autonomy names them: <tf_prefix>/<drone_frame_id>_link and the cameras.
  std::string tf_prefix_key, tf_prefix;
  if (pnh.searchParam("tf_prefix", tf_prefix_key)) pnh.param<std::string>(tf_prefix_key, tf_prefix, "");
  const std::string drone_frame_id = param<std::string>(pnh, "drone_frame_id", "ardrone_base");
  base_frame_ = resolveFrame(tf_prefix, drone_frame_id + "_link");
  front_frame_ = resolveFrame(tf_prefix, drone_frame_id + "_frontcam");
  bottom_frame_ = resolveFrame(tf_prefix, drone_frame_id + "_bottomcam");
  odom_frame_ = resolveFrame(tf_prefix, "odom");
  expected_rate_hz_ = cfg.navdata_demo ? 15.0 : 200.0;
  cfg.validate();  // throws naming the bad parameter

  navdata_pub_ = nh.advertise<pf_tracker::Navdata>("ardrone/navdata", 50);
  extra_pub_ = nh.advertise<pf_tracker::NavdataExtra>("ardrone/navdata_extra", 50);
  imu_pub_ = nh.advertise<sensor_msgs::Imu>("ardrone/imu", 50);
  mag_pub_ = nh.advertise<geometry_msgs::Vector3Stamped>("ardrone/mag", 50);
  odom_pub_ = nh.advertise<nav_msgs::Odometry>("ardrone/odometry", 50);
  tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  link_ = std::make_unique<ardrone::ArdroneLink>(
      cfg, [this](const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a) { onNavdata(n, a); });

  cmd_vel_sub_ = nh.subscribe("cmd_vel", 10, &ArdroneDriverNodelet::onCmdVel, this,
                              ros::TransportHints().tcpNoDelay());
  takeoff_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/takeoff", 1, [this](const std_msgs::Empty::ConstPtr&) {
    NODELET_INFO("takeoff");
    link_->takeoff();
  });
  land_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/land", 1, [this](const std_msgs::Empty::ConstPtr&) {
    NODELET_INFO("land");
    link_->land();
  });
  reset_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/reset", 1, [this](const std_msgs::Empty::ConstPtr&) {
    NODELET_WARN("reset: toggling emergency");
    link_->reset();
  });
  // The firmware tilt limit in flight: asked by the controller after its identification flight,
  // published (latched) once the drone's dump shows it.
  tilt_pub_ = nh.advertise<std_msgs::Float64>("ardrone/tilt_limit", 1, /*latch=*/true);
  tilt_request_sub_ = nh.subscribe<std_msgs::Float64>("ardrone/set_tilt_limit", 1, [this](const std_msgs::Float64::ConstPtr& m) {
    std::string error;
    if (link_->requestTiltLimit(m->data, &error)) NODELET_INFO("tilt limit %.3f rad requested", m->data);
    else NODELET_ERROR("tilt limit request rejected: %s", error.c_str());
  });
  flattrim_srv_ = nh.advertiseService("ardrone/flattrim", &ArdroneDriverNodelet::onFlatTrim, this);
  led_srv_ = nh.advertiseService("ardrone/setledanimation", &ArdroneDriverNodelet::onLed, this);
  anim_srv_ = nh.advertiseService("ardrone/setflightanimation", &ArdroneDriverNodelet::onFlightAnim, this);

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("ardrone@" + cfg.drone_ip);
  updater_->add("AR.Drone link", this, &ArdroneDriverNodelet::diagnose);
  diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { updater_->update(); });
  loop_timer_ = nh.createTimer(ros::Duration(1.0 / looprate_hz), &ArdroneDriverNodelet::onLoop, this);

  link_->start();
  NODELET_INFO("AR.Drone driver for %s: commands every %.0f ms, cmd_vel timeout %.2f s, navdata %s, "
               "published %s, frame %s",
               cfg.drone_ip.c_str(), cfg.command_period_s * 1e3, cfg.cmd_vel_timeout_s,
               cfg.navdata_demo ? "demo (15 Hz)" : "full (200 Hz)",
               realtime_navdata_ ? "as it arrives" : ("at looprate " + std::to_string(looprate_hz) + " Hz").c_str(),
               base_frame_.c_str());
}

void ArdroneDriverNodelet::onCmdVel(const geometry_msgs::Twist::ConstPtr& msg) {
  std::string error;
  if (!link_->setCommand(toVelocityCommand(*msg), &error)) {
    NODELET_WARN_THROTTLE(1.0, "cmd_vel rejected, hovering: %s", error.c_str());
  }
}

void ArdroneDriverNodelet::onNavdata(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a) {
  // Called on the link's I/O thread; ros::Publisher::publish is thread-safe.
  const ros::Time stamp = ros::Time::now();
  if (realtime_navdata_) {
    publishNavdata(n, a, stamp);
    return;
  }
  std::lock_guard<std::mutex> lock(latest_mutex_);
  latest_ = n;
  latest_converted_ = a;
  latest_stamp_ = stamp;
  ++latest_id_;
}

void ArdroneDriverNodelet::onLoop(const ros::TimerEvent&) {
  {
    const ardrone::LinkStats st = link_->stats();
    if (st.config_verified && st.euler_angle_max_rad > 0.0 && st.euler_angle_max_rad != published_tilt_rad_) {
      std_msgs::Float64 m;
      m.data = st.euler_angle_max_rad;
      tilt_pub_.publish(m);
      published_tilt_rad_ = st.euler_angle_max_rad;
      NODELET_INFO("firmware tilt limit %.3f rad (read back)", m.data);
    }
  }
  if (!realtime_navdata_) {
    ardrone::Navdata n;
    ardrone::AutonomyNavdata a;
    ros::Time stamp;
    bool fresh = false;
    {
      std::lock_guard<std::mutex> lock(latest_mutex_);
      if (latest_id_ != published_id_) {
        n = latest_;
        a = latest_converted_;
        stamp = latest_stamp_;
        published_id_ = latest_id_;
        fresh = true;
      }
    }
    if (fresh) publishNavdata(n, a, stamp);  // only a new packet, as ardrone_autonomy's loop
  }
  // ardrone_autonomy publishes the camera transforms every fifth loop.
  if (loop_count_++ % 5 == 0) {
    constexpr double kDeg = M_PI / 180.0;
    const ros::Time now = ros::Time::now();
    tf_->sendTransform(transform(base_frame_, front_frame_, 0.21, 0.0, 0.0, -90.0 * kDeg, 0.0, -90.0 * kDeg, now));
    tf_->sendTransform(transform(base_frame_, bottom_frame_, 0.0, -0.02, 0.0, 180.0 * kDeg, 0.0, 90.0 * kDeg, now));
  }
}

void ArdroneDriverNodelet::publishNavdata(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a,
                                          const ros::Time& stamp) {
  pf_tracker::Navdata msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = base_frame_;
  toNavdataMsg(n, a, msg);
  navdata_pub_.publish(msg);
  pf_tracker::NavdataExtra extra;
  extra.header = msg.header;
  toNavdataExtraMsg(n, a, extra);
  extra_pub_.publish(extra);
  sensor_msgs::Imu imu;
  imu.header = msg.header;
  toImuMsg(a, imu);
  imu_pub_.publish(imu);
  geometry_msgs::Vector3Stamped mag;
  mag.header = msg.header;
  if (toMagMsg(a, mag)) mag_pub_.publish(mag);  // ardrone_autonomy skips a zero field
  if (n.demo) {
    nav_msgs::Odometry odom;
    {
      std::lock_guard<std::mutex> lock(odom_mutex_);
      try {
        toOdometryMsg(odometry_.update(*n.demo, stamp.toSec()), odom);
      } catch (const std::invalid_argument& e) {
        NODELET_WARN_THROTTLE(1.0, "odometry not updated: %s", e.what());
        return;
      }
    }
    odom.header.stamp = stamp;
    odom.header.frame_id = odom_frame_;
    odom.child_frame_id = base_frame_;
    odom_pub_.publish(odom);
    geometry_msgs::TransformStamped t;
    t.header = odom.header;
    t.child_frame_id = base_frame_;
    t.transform.translation.x = odom.pose.pose.position.x;
    t.transform.translation.y = odom.pose.pose.position.y;
    t.transform.translation.z = odom.pose.pose.position.z;
    t.transform.rotation = odom.pose.pose.orientation;
    tf_->sendTransform(t);
  }
}

bool ArdroneDriverNodelet::onFlatTrim(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  link_->flatTrim();
  return true;
}

bool ArdroneDriverNodelet::onLed(LedAnim::Request& req, LedAnim::Response& res) {
  try {
    link_->ledAnimation(ardrone::firmwareLedAnimation(req.type), req.freq, req.duration);
    res.result = true;
  } catch (const std::invalid_argument& e) {
    NODELET_WARN("setledanimation refused: %s", e.what());
    res.result = false;
  }
  return true;
}

bool ArdroneDriverNodelet::onFlightAnim(FlightAnim::Request& req, FlightAnim::Response& res) {
  try {
    link_->flightAnimation(req.type, static_cast<int>(req.duration));
    res.result = true;
  } catch (const std::invalid_argument& e) {
    NODELET_WARN("setflightanimation refused: %s", e.what());
    res.result = false;
  }
  return true;
}

void ArdroneDriverNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const ardrone::LinkHealth h = ardrone::assessLink(link_->stats(), expected_rate_hz_);
  stat.summary(static_cast<unsigned char>(h.level), h.summary);
  for (const auto& kv : h.values) stat.add(kv.first, kv.second);
}

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::ArdroneDriverNodelet, nodelet::Nodelet)
