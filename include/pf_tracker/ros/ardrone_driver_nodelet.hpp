// ArdroneDriverNodelet: ardrone_autonomy's ROS interface over pf_tracker's ArdroneLink (core).
//
// Subscribes (public handle): cmd_vel, ardrone/takeoff, ardrone/land, ardrone/reset.
// Publishes: ardrone/navdata (pf_tracker/Navdata), ardrone/imu (sensor_msgs/Imu), /diagnostics.
// Services: ardrone/flattrim (std_srvs/Empty), ardrone/setledanimation (pf_tracker/LedAnim),
//           ardrone/setflightanimation (pf_tracker/FlightAnim).
// Parameters (private): drone_ip, looprate [Hz], euler_angle_max [rad], control_vz_max [mm/s],
//   control_yaw [rad/s], altitude_max [mm], outdoor, flight_without_shell, navdata_demo,
//   cmd_vel_timeout [s], navdata_timeout [s], drone_frame_id. A bad value throws from onInit.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Empty.h>

#include <memory>
#include <string>

#include "pf_tracker/FlightAnim.h"
#include "pf_tracker/LedAnim.h"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"

namespace pf_tracker {

class ArdroneDriverNodelet : public nodelet::Nodelet {
 public:
  ~ArdroneDriverNodelet() override;

 private:
  void onInit() override;
  void onCmdVel(const geometry_msgs::Twist::ConstPtr& msg);
  void onNavdata(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a);
  bool onFlatTrim(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool onLed(LedAnim::Request& req, LedAnim::Response& res);
  bool onFlightAnim(FlightAnim::Request& req, FlightAnim::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  std::unique_ptr<ardrone::ArdroneLink> link_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::Subscriber cmd_vel_sub_, takeoff_sub_, land_sub_, reset_sub_;
  ros::Publisher navdata_pub_, imu_pub_;
  ros::ServiceServer flattrim_srv_, led_srv_, anim_srv_;
  ros::Timer diag_timer_;
  std::string frame_id_;
  double expected_rate_hz_ = 200.0;
};

}  // namespace pf_tracker
