// ROS <-> core conversions for the obstacle map nodelet: poses, mocap bodies, obstacles, rviz markers.
#pragma once

#include "pf_tracker/BodyState.h"
#include "pf_tracker/Obstacle.h"
#include "pf_tracker/core/map/obstacle_map.hpp"

#include <geometry_msgs/Pose.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>

namespace pf_tracker {

/// Pose message -> isometry. An all-zero quaternion means identity; otherwise the quaternion is
/// normalised. Throws std::invalid_argument naming `field` on NaN/Inf.
inline Eigen::Isometry3d toIsometry(const geometry_msgs::Pose& p, const std::string& field) {
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (!t.allFinite() || !q.coeffs().allFinite()) throw std::invalid_argument(field + " must be finite");
  if (q.norm() < 1e-9) q = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

inline void toMsg(const Eigen::Vector3d& v, geometry_msgs::Vector3* m) {
  m->x = v.x();
  m->y = v.y();
  m->z = v.z();
}

inline void toMsg(const Eigen::Vector3d& v, geometry_msgs::Point* m) {
  m->x = v.x();
  m->y = v.y();
  m->z = v.z();
}

inline geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T) {
  geometry_msgs::Pose p;
  toMsg(Eigen::Vector3d(T.translation()), &p.position);
  const Eigen::Quaterniond q(T.linear());
  p.orientation.w = q.w();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  return p;
}

inline Obstacle toMsg(const ObstacleInfo& o) {
  Obstacle m;
  m.id = o.id;
  m.clearance_m = o.clearance_m;
  toMsg(o.normal_W, &m.normal);
  toMsg(o.nearest_point_W, &m.nearest_point);
  toMsg(o.velocity_W, &m.velocity);
  return m;
}

/// A mocap body as an obstacle. Drones without a shape get a sphere of default_drone_radius_m, targets
/// (people) without one a vertical cylinder of default_target_radius_m, 4 m tall around the tracked
/// point (so the person's height and where the marker sits do not matter); a stale body keeps its last
/// pose with zero velocity (its velocity estimate is no longer current).
/// Throws std::invalid_argument naming the body on a bad shape or a non-finite state.
inline MovingBody toMovingBody(const BodyState& b, double default_drone_radius_m,
                               double default_target_radius_m = 0.25) {
  MovingBody body;
  body.name = b.name;
  const std::string f = "body '" + b.name + "'";
  if (b.shape.empty()) {
    if (b.role == BodyState::ROLE_DRONE) {
      body.shape = Shape::sphere(default_drone_radius_m);
    } else if (b.role == BodyState::ROLE_TARGET) {
      body.shape = Shape::cylinder(default_target_radius_m, 4.0);
    } else {
      throw std::invalid_argument(f + " has no shape");
    }
  } else {
    body.shape = Shape::fromName(b.shape, b.dimensions, f + ".shape");
  }
  body.T_W_B = toIsometry(b.pose, f + ".pose");
  body.velocity_W = b.stale ? Eigen::Vector3d::Zero()
                            : Eigen::Vector3d(b.twist.linear.x, b.twist.linear.y, b.twist.linear.z);
  if (!body.velocity_W.allFinite()) throw std::invalid_argument(f + ".twist must be finite");
  return body;
}

/// rviz markers: one CUBE_LIST per octomap layer (posed with the layer, voxel centres in the map frame),
/// one shape plus one text label per primitive. Starts with DELETEALL so removed obstacles disappear.
inline visualization_msgs::MarkerArray mapMarkers(const ObstacleMap& map, const std::string& frame,
                                                  const ros::Time& stamp) {
  visualization_msgs::MarkerArray out;
  visualization_msgs::Marker clear;
  clear.action = visualization_msgs::Marker::DELETEALL;
  out.markers.push_back(clear);
  int id = 0;
  for (const auto& layer : map.layers()) {
    visualization_msgs::Marker m;
    m.header.frame_id = frame;
    m.header.stamp = stamp;
    m.ns = "octomap/" + layer.name;
    m.id = id++;
    m.type = visualization_msgs::Marker::CUBE_LIST;
    m.pose = toPoseMsg(layer.T_W_M);
    m.scale.x = m.scale.y = m.scale.z = layer.field.resolution();
    m.color.r = 0.45f;
    m.color.g = 0.5f;
    m.color.b = 0.6f;
    m.color.a = 0.6f;
    for (const int32_t c : layer.field.occupiedCells()) {
      geometry_msgs::Point p;
      toMsg(layer.field.cellCenter(c), &p);
      m.points.push_back(p);
    }
    out.markers.push_back(m);
  }
  for (const auto& kv : map.primitives()) {
    const PrimitiveObstacle& p = kv.second;
    visualization_msgs::Marker m;
    m.header.frame_id = frame;
    m.header.stamp = stamp;
    m.ns = "primitives";
    m.id = id++;
    m.pose = toPoseMsg(p.T_W_O);
    m.color.r = 0.9f;
    m.color.g = 0.4f;
    m.color.b = 0.1f;
    m.color.a = 0.8f;
    switch (p.shape.type) {
      case Shape::Type::Sphere:
        m.type = visualization_msgs::Marker::SPHERE;
        m.scale.x = m.scale.y = m.scale.z = 2.0 * p.shape.size.x();
        break;
      case Shape::Type::Box:
        m.type = visualization_msgs::Marker::CUBE;
        m.scale.x = p.shape.size.x();
        m.scale.y = p.shape.size.y();
        m.scale.z = p.shape.size.z();
        break;
      case Shape::Type::Cylinder:
        m.type = visualization_msgs::Marker::CYLINDER;
        m.scale.x = m.scale.y = 2.0 * p.shape.size.x();
        m.scale.z = p.shape.size.y();
        break;
    }
    out.markers.push_back(m);
    visualization_msgs::Marker label = m;
    label.ns = "primitive_ids";
    label.id = id++;
    label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    label.text = p.id;
    label.pose.position.z += 0.5 * p.shape.boundingRadius() + 0.25;
    label.pose.orientation = geometry_msgs::Quaternion();
    label.pose.orientation.w = 1.0;
    label.scale.x = label.scale.y = 0.0;
    label.scale.z = 0.2;
    label.color.r = label.color.g = label.color.b = label.color.a = 1.0f;
    out.markers.push_back(label);
  }
  return out;
}

}  // namespace pf_tracker
