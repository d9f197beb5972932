// ROS <-> core conversions of the AR.Drone driver (header-only, used by ArdroneDriverNodelet).
#pragma once

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <tf2/LinearMath/Quaternion.h>

#include <cmath>
#include <string>

#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"
#include "pf_tracker/core/ardrone/autonomy_interface.hpp"

namespace pf_tracker {

inline ardrone::VelocityCommand toVelocityCommand(const geometry_msgs::Twist& t) {
  ardrone::VelocityCommand v;
  v.linear_x = t.linear.x;
  v.linear_y = t.linear.y;
  v.linear_z = t.linear.z;
  v.angular_x = t.angular.x;
  v.angular_y = t.angular.y;
  v.angular_z = t.angular.z;
  return v;
}

inline void toNavdataMsg(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a, pf_tracker::Navdata& m) {
  m.batteryPercent = a.batteryPercent;
  m.state = a.state;
  m.magX = a.magX;
  m.magY = a.magY;
  m.magZ = a.magZ;
  m.pressure = a.pressure;
  m.temp = a.temp;
  m.wind_speed = a.wind_speed;
  m.wind_angle = a.wind_angle;
  m.wind_comp_angle = a.wind_comp_angle;
  m.rotX = a.rotX;
  m.rotY = a.rotY;
  m.rotZ = a.rotZ;
  m.altd = a.altd;
  m.vx = a.vx;
  m.vy = a.vy;
  m.vz = a.vz;
  m.ax = a.ax;
  m.ay = a.ay;
  m.az = a.az;
  m.motor1 = a.motor[0];
  m.motor2 = a.motor[1];
  m.motor3 = a.motor[2];
  m.motor4 = a.motor[3];
  m.tags_count = a.tags_count;
  m.tags_type.clear();
  m.tags_xc.clear();
  m.tags_yc.clear();
  m.tags_width.clear();
  m.tags_height.clear();
  m.tags_orientation.clear();
  m.tags_distance.clear();
  if (n.vision_detect) {
    const auto& v = *n.vision_detect;
    for (std::uint32_t i = 0; i < a.tags_count; ++i) {
      m.tags_type.push_back(v.type[i]);
      m.tags_xc.push_back(v.xc[i]);
      m.tags_yc.push_back(v.yc[i]);
      m.tags_width.push_back(v.width[i]);
      m.tags_height.push_back(v.height[i]);
      m.tags_orientation.push_back(v.orientation_angle[i]);
      m.tags_distance.push_back(static_cast<float>(v.dist[i]));
    }
  }
  m.tm = a.tm;
}

inline void toNavdataExtraMsg(const ardrone::Navdata& n, const ardrone::AutonomyNavdata& a,
                              pf_tracker::NavdataExtra& m) {
  m.batteryPercent = a.batteryPercent;
  m.state = a.state;
  m.ctrl_state = n.demo ? n.demo->ctrl_state : 0;
  m.drone_state = n.state;
  m.sequence = n.sequence;
}

/// ardrone/mag as ardrone_autonomy: magX/Y/Z normalised to unit length; false (not published) when
/// the field is (almost) zero.
inline bool toMagMsg(const ardrone::AutonomyNavdata& a, geometry_msgs::Vector3Stamped& m) {
  const double norm = std::sqrt(static_cast<double>(a.magX) * a.magX + static_cast<double>(a.magY) * a.magY +
                                static_cast<double>(a.magZ) * a.magZ);
  if (!(norm > 1e-9)) return false;
  m.vector.x = a.magX / norm;
  m.vector.y = a.magY / norm;
  m.vector.z = a.magZ / norm;
  return true;
}

inline void toOdometryMsg(const ardrone::AutonomyOdometry::Pose& p, nav_msgs::Odometry& o) {
  o.pose.pose.position.x = p.x_m;
  o.pose.pose.position.y = p.y_m;
  o.pose.pose.position.z = p.z_m;
  tf2::Quaternion q;
  q.setRPY(p.roll_rad, p.pitch_rad, p.yaw_rad);
  o.pose.pose.orientation.x = q.x();
  o.pose.pose.orientation.y = q.y();
  o.pose.pose.orientation.z = q.z();
  o.pose.pose.orientation.w = q.w();
  o.twist.twist.linear.x = p.vx_mps;
  o.twist.twist.linear.y = p.vy_mps;
  o.twist.twist.linear.z = p.vz_mps;
}

inline void toImuMsg(const ardrone::AutonomyNavdata& a, sensor_msgs::Imu& imu) {
  constexpr double kDeg = M_PI / 180.0;
  constexpr double kG = 9.80665;
  tf2::Quaternion q;
  q.setRPY(a.rotX * kDeg, a.rotY * kDeg, a.rotZ * kDeg);
  imu.orientation.x = q.x();
  imu.orientation.y = q.y();
  imu.orientation.z = q.z();
  imu.orientation.w = q.w();
  if (a.has_imu) {
    imu.angular_velocity.x = a.gyro_dps[0] * kDeg;
    imu.angular_velocity.y = a.gyro_dps[1] * kDeg;
    imu.angular_velocity.z = a.gyro_dps[2] * kDeg;
    imu.linear_acceleration.x = a.ax * kG;
    imu.linear_acceleration.y = a.ay * kG;
    imu.linear_acceleration.z = a.az * kG;
  } else {
    imu.angular_velocity_covariance[0] = -1.0;  // REP-145: not provided (demo navdata)
    imu.linear_acceleration_covariance[0] = -1.0;
  }
}

}  // namespace pf_tracker
