#include "pf_tracker/ros/ardrone_driver_nodelet.hpp"

#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/Imu.h>

#include <stdexcept>

#include "pf_tracker/Navdata.h"
#include "pf_tracker/ros/ardrone_conversions.hpp"

namespace pf_tracker {

namespace {
template <class T>
T param(ros::NodeHandle& pnh, const std::string& name, const T& fallback) {
  T v;
  pnh.param<T>(name, v, fallback);
  return v;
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
  const double looprate_hz = param(pnh, "looprate", 50.0);
  if (!(looprate_hz >= 1.0 / 0.03 && looprate_hz <= 1000.0)) {
    throw std::invalid_argument("looprate must be in [33.4, 1000] Hz (commands every <= 30 ms), got " +
                                std::to_string(looprate_hz));
  }
  cfg.command_period_s = 1.0 / looprate_hz;
  cfg.euler_angle_max_rad = param(pnh, "euler_angle_max", cfg.euler_angle_max_rad);
  cfg.control_vz_max_mmps = param(pnh, "control_vz_max", cfg.control_vz_max_mmps);
  cfg.control_yaw_radps = param(pnh, "control_yaw", cfg.control_yaw_radps);
  cfg.altitude_max_mm = param(pnh, "altitude_max", cfg.altitude_max_mm);
  cfg.outdoor = param(pnh, "outdoor", cfg.outdoor);
  cfg.flight_without_shell = param(pnh, "flight_without_shell", cfg.flight_without_shell);
  cfg.navdata_demo = param(pnh, "navdata_demo", cfg.navdata_demo);
  cfg.cmd_vel_timeout_s = param(pnh, "cmd_vel_timeout", cfg.cmd_vel_timeout_s);
  cfg.navdata_timeout_s = param(pnh, "navdata_timeout", cfg.navdata_timeout_s);
  frame_id_ = param<std::string>(pnh, "drone_frame_id", "ardrone_base");
  expected_rate_hz_ = cfg.navdata_demo ? 15.0 : 200.0;
  cfg.validate();  // throws naming the bad parameter

  navdata_pub_ = nh.advertise<pf_tracker::Navdata>("ardrone/navdata", 50);
  imu_pub_ = nh.advertise<sensor_msgs::Imu>("ardrone/imu", 50);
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
  flattrim_srv_ = nh.advertiseService("ardrone/flattrim", &ArdroneDriverNodelet::onFlatTrim, this);
  led_srv_ = nh.advertiseService("ardrone/setledanimation", &ArdroneDriverNodelet::onLed, this);
  anim_srv_ = nh.advertiseService("ardrone/setflightanimation", &ArdroneDriverNodelet::onFlightAnim, this);

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("ardrone@" + cfg.drone_ip);
  updater_->add("AR.Drone link", this, &ArdroneDriverNodelet::diagnose);
  diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { updater_->update(); });

  link_->start();
  NODELET_INFO("AR.Drone driver for %s: commands every %.0f ms, cmd_vel timeout %.2f s, navdata %s",
               cfg.drone_ip.c_str(), cfg.command_period_s * 1e3, cfg.cmd_vel_timeout_s,
               cfg.navdata_demo ? "demo (15 Hz)" : "full (200 Hz)");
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
  pf_tracker::Navdata msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id_;
  toNavdataMsg(n, a, msg);
  navdata_pub_.publish(msg);
  sensor_msgs::Imu imu;
  imu.header = msg.header;
  toImuMsg(a, imu);
  imu_pub_.publish(imu);
}

bool ArdroneDriverNodelet::onFlatTrim(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  link_->flatTrim();
  return true;
}

bool ArdroneDriverNodelet::onLed(LedAnim::Request& req, LedAnim::Response& res) {
  try {
    link_->ledAnimation(req.type, req.freq, req.duration);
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
