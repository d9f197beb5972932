// ROS <-> core glue for the motion-capture part: parameter loading into BodyFilterConfig and
// conversions between the core estimate and nav_msgs/Odometry / pf_tracker/BodyState.
#pragma once

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Quaternion.h>
#include <nav_msgs/Odometry.h>
#include <ros/node_handle.h>

#include <Eigen/Geometry>

#include <string>

#include "pf_tracker/BodyState.h"
#include "pf_tracker/core/mocap/body_config.hpp"
#include "pf_tracker/core/mocap/body_filter.hpp"

namespace pf_tracker {

/// Reads the filter parameters (names as in BodyFilterConfig, e.g. ~stale_after, ~jump_gate) and
/// validates them (throws std::invalid_argument naming the parameter).
inline BodyFilterConfig loadBodyFilterConfig(const ros::NodeHandle& pnh) {
  BodyFilterConfig c;
  pnh.param("position_noise", c.position_noise_m, c.position_noise_m);
  pnh.param("yaw_noise", c.yaw_noise_rad, c.yaw_noise_rad);
  pnh.param("jerk_psd", c.jerk_psd, c.jerk_psd);
  pnh.param("yaw_jerk_psd", c.yaw_jerk_psd, c.yaw_jerk_psd);
  pnh.param("jump_gate", c.jump_gate_m, c.jump_gate_m);
  pnh.param("yaw_gate", c.yaw_gate_rad, c.yaw_gate_rad);
  pnh.param("jump_reset_count", c.jump_reset_count, c.jump_reset_count);
  pnh.param("frozen_after_identical", c.frozen_after_identical, c.frozen_after_identical);
  pnh.param("stale_after", c.stale_after_s, c.stale_after_s);
  pnh.param("min_samples", c.min_samples, c.min_samples);
  c.validate();
  return c;
}

inline Eigen::Vector3d toEigen(const geometry_msgs::Point& p) { return Eigen::Vector3d(p.x, p.y, p.z); }
inline Eigen::Vector3d toEigen(const geometry_msgs::Vector3& p) { return Eigen::Vector3d(p.x, p.y, p.z); }
inline Eigen::Quaterniond toEigen(const geometry_msgs::Quaternion& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }

inline geometry_msgs::Pose toPoseMsg(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.w = q.w();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  return m;
}

/// Odometry of one body. header.frame_id = child_frame_id = world_frame: pose AND twist are in the
/// world frame (REP-105 would put the twist in child_frame_id; naming the world frame there says so).
/// Angular x/y are not estimated: their variance is set to kUnknownVariance.
inline nav_msgs::Odometry toOdometry(const BodyEstimate& e, const std::string& world_frame) {
  constexpr double kUnknownVariance = 1e6;
  nav_msgs::Odometry o;
  o.header.stamp.fromSec(e.stamp_s);
  o.header.frame_id = world_frame;
  o.child_frame_id = world_frame;
  o.pose.pose = toPoseMsg(e.position_W, e.orientation_W);
  o.twist.twist.linear.x = e.velocity_W.x();
  o.twist.twist.linear.y = e.velocity_W.y();
  o.twist.twist.linear.z = e.velocity_W.z();
  o.twist.twist.angular.z = e.yaw_rate_radps;
  for (int i = 0; i < 3; ++i) {
    o.pose.covariance[i * 7] = e.position_var_m2[i];
    o.twist.covariance[i * 7] = e.velocity_var_m2ps2[i];
  }
  o.pose.covariance[21] = o.pose.covariance[28] = 1e-4;  // roll/pitch straight from the mocap [rad^2]
  o.pose.covariance[35] = e.yaw_var_rad2;
  o.twist.covariance[21] = o.twist.covariance[28] = kUnknownVariance;
  o.twist.covariance[35] = e.yaw_rate_var_rad2ps2;
  return o;
}

/// Array entry of one body; stale = not usable (never seen, older than stale_after, or still warming up).
inline BodyState toBodyState(const BodyConfig& cfg, const BodyFilter& f, double now_s, bool usable,
                             const std::string& world_frame) {
  BodyState s;
  const BodyEstimate& e = f.estimate();
  s.header.stamp.fromSec(f.initialized() ? e.stamp_s : now_s);
  s.header.frame_id = world_frame;
  s.name = cfg.name;
  s.role = static_cast<std::uint8_t>(cfg.role);
  s.stale = !usable;
  s.age_s = f.initialized() ? now_s - e.stamp_s : -1.0;
  s.pose = toPoseMsg(e.position_W, e.orientation_W);
  s.twist.linear.x = e.velocity_W.x();
  s.twist.linear.y = e.velocity_W.y();
  s.twist.linear.z = e.velocity_W.z();
  s.twist.angular.z = e.yaw_rate_radps;
  s.shape = cfg.shape;
  s.dimensions = cfg.dimensions;
  return s;
}

/// tf frame ids may carry a leading '/' (tf1 style); compare without it.
inline std::string stripSlash(const std::string& f) { return !f.empty() && f[0] == '/' ? f.substr(1) : f; }

}  // namespace pf_tracker
