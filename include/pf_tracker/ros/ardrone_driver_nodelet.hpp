// ArdroneDriverNodelet: ardrone_autonomy's ROS interface over pf_tracker's ArdroneLink (core).
//
// Subscribes (public handle): cmd_vel, ardrone/takeoff, ardrone/land, ardrone/reset.
// Publishes: ardrone/navdata (pf_tracker/Navdata: exactly ardrone_autonomy's fields and MD5),
//   ardrone/navdata_extra (pf_tracker/NavdataExtra: state bits, sequence), ardrone/imu
//   (sensor_msgs/Imu), ardrone/mag (geometry_msgs/Vector3Stamped, normalised), ardrone/odometry
//   (nav_msgs/Odometry), TF odom -> <base> and <base> -> front / bottom camera, /diagnostics.
// Services: ardrone/flattrim (std_srvs/Empty), ardrone/setledanimation (LedAnim, ardrone_autonomy
//   ids 0..13), ardrone/setflightanimation (FlightAnim, CONFIG control:flight_anim, 0 = default ms).
// Parameters (private), read as ardrone_autonomy reads them (numbers for booleans accepted):
//   drone_ip, looprate [Hz] (publish loop), realtime_navdata, command_rate [Hz] (REF+PCMD),
//   euler_angle_max [rad], control_vz_max [mm/s], control_yaw [rad/s], altitude_max [mm], outdoor,
//   flight_without_shell, navdata_demo, cmd_vel_timeout [s], navdata_timeout [s], drone_frame_id,
//   tf_prefix (searched upwards). A bad value throws from onInit naming it.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Float64.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/transform_broadcaster.h>

#include <memory>
#include <mutex>
#include <string>

#include "pf_tracker/FlightAnim.h"
#include "pf_tracker/LedAnim.h"
#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"
#include "pf_tracker/core/ardrone/autonomy_interface.hpp"

namespace pf_tracker {

class ArdroneDriverNodelet : public nodelet::Nodelet {
 public:
  ~ArdroneDriverNodelet() override;

 private:
  void onInit() override;
  void onCmdVel(const geometry_msgs::Twist::ConstPtr& msg);
  void onNavdata(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a);
  void publishNavdata(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a, const ros::Time& stamp);
  void onLoop(const ros::TimerEvent&);
  bool onFlatTrim(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool onLed(LedAnim::Request& req, LedAnim::Response& res);
  bool onFlightAnim(FlightAnim::Request& req, FlightAnim::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  std::unique_ptr<ardrone::ArdroneLink> link_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  ros::Subscriber cmd_vel_sub_, takeoff_sub_, land_sub_, reset_sub_, tilt_request_sub_;
  ros::Publisher navdata_pub_, extra_pub_, imu_pub_, mag_pub_, odom_pub_;
  ros::Publisher tilt_pub_;         // ardrone/tilt_limit (latched): the limit read back from the drone
  double published_tilt_rad_ = 0.0;  // the last value on it (0: none yet)
  ros::ServiceServer flattrim_srv_, led_srv_, anim_srv_;
  ros::Timer diag_timer_, loop_timer_;
  std::string base_frame_, front_frame_, bottom_frame_, odom_frame_;
  double expected_rate_hz_ = 200.0;
  bool realtime_navdata_ = true;
  int loop_count_ = 0;
  // Latest packet for the looprate publisher (realtime_navdata false), and the odometry.
  std::mutex latest_mutex_;
  ardrone::Navdata latest_;
  ardrone::AutonomyNavdata latest_converted_;
  ros::Time latest_stamp_;
  std::uint64_t latest_id_ = 0, published_id_ = 0;
  std::mutex odom_mutex_;
  ardrone::AutonomyOdometry odometry_;
};

}  // namespace pf_tracker
