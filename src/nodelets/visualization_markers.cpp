#include "pf_tracker/ros/visualization_markers.hpp"

#include <geometry_msgs/Point.h>

#include <cmath>
#include <stdexcept>

namespace pf_tracker {
namespace {

using visualization_msgs::Marker;

/// Marker heights and widths [m] (purely cosmetic).
constexpr double kBodyThickness_m = 0.08;
constexpr double kArrowShaft_m = 0.05;
constexpr double kArrowHead_m = 0.10;
constexpr double kLineWidth_m = 0.03;
constexpr double kRayWidth_m = 0.015;
constexpr double kGoalDiameter_m = 0.12;
constexpr double kLabelLift_m = 0.5;
/// Heading and field arrows start this far above the body's centre, so the disc does not hide them [m].
constexpr double kArrowLift_m = 0.06;
/// The heading arrow is the drone's colour mixed with this much white, to stand out from the disc.
constexpr float kHeadingTint = 0.5F;
/// Obstacle shapes are drawn this much smaller than the body [m]: target_sim's drag handle has the
/// body's exact size and must stay on top to be grabbed with the mouse (and no z-fighting).
constexpr double kObstacleInset_m = 0.01;

std_msgs::ColorRGBA colour(const viz::Rgba& c, float alpha_scale = 1.0F) {
  std_msgs::ColorRGBA out;
  out.r = c.r;
  out.g = c.g;
  out.b = c.b;
  out.a = c.a * alpha_scale;
  return out;
}

geometry_msgs::Point point(const Eigen::Vector3d& p) {
  geometry_msgs::Point out;
  out.x = p.x();
  out.y = p.y();
  out.z = p.z();
  return out;
}

Eigen::Vector3d vec(const geometry_msgs::Point& p) { return {p.x, p.y, p.z}; }
Eigen::Vector3d vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }

class Builder {
 public:
  Builder(const std::string& frame_id, const ros::Time& stamp) {
    Marker clear;
    clear.header.frame_id = frame_id;
    clear.header.stamp = stamp;
    clear.action = Marker::DELETEALL;
    array_.markers.push_back(clear);
    frame_id_ = frame_id;
    stamp_ = stamp;
  }
  Marker& add(const std::string& ns, int type, const viz::Rgba& c, float alpha_scale = 1.0F) {
    Marker m;
    m.header.frame_id = frame_id_;
    m.header.stamp = stamp_;
    m.ns = ns;
    m.id = next_id_[ns]++;
    m.type = type;
    m.action = Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = m.scale.z = 1.0;
    m.color = colour(c, alpha_scale);
    array_.markers.push_back(m);
    return array_.markers.back();
  }
  void arrow(const std::string& ns, const Eigen::Vector3d& from, const Eigen::Vector3d& to, const viz::Rgba& c) {
    Marker& m = add(ns, Marker::ARROW, c);
    m.points = {point(from), point(to)};
    m.scale.x = kArrowShaft_m;
    m.scale.y = kArrowHead_m;
    m.scale.z = kArrowHead_m;
  }
  void strip(const std::string& ns, const std::vector<Eigen::Vector3d>& pts, const viz::Rgba& c, float alpha) {
    if (pts.size() < 2) {
      return;
    }
    Marker& m = add(ns, Marker::LINE_STRIP, c, alpha);
    m.scale.x = kLineWidth_m;
    for (const auto& p : pts) {
      m.points.push_back(point(p));
    }
  }
  void text(const std::string& ns, const Eigen::Vector3d& at, const std::string& s, double height_m) {
    Marker& m = add(ns, Marker::TEXT_VIEW_FACING, viz::commandColour());
    m.pose.position = point(at);
    m.scale.z = height_m;
    m.text = s;
  }
  visualization_msgs::MarkerArray take() { return std::move(array_); }

 private:
  visualization_msgs::MarkerArray array_;
  std::map<std::string, int> next_id_;
  std::string frame_id_;
  ros::Time stamp_;
};

void addDrone(Builder& b, const std::string& name, const DroneScene& d, const viz::VisualizationConfig& cfg) {
  if (!d.odom) {
    return;  // nothing to place the drone at
  }
  const auto& pose = d.odom->pose.pose;
  const Eigen::Vector3d p_W = vec(pose.position);
  double yaw_rad = 0.0;
  try {
    yaw_rad = viz::yawOf(pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z);
  } catch (const std::invalid_argument&) {
    return;  // invalid odometry is not drawn; the controller reports it in its state
  }
  if (!p_W.allFinite()) {
    return;
  }
  const viz::Rgba c = viz::droneColour(d.colour_index);

  Marker& body = b.add(name + "/body", Marker::CYLINDER, c, 0.85F);
  body.pose = pose;
  body.scale.x = body.scale.y = 2.0 * cfg.hull_radius_m;
  body.scale.z = kBodyThickness_m;
  const Eigen::Vector3d arrow_W = p_W + Eigen::Vector3d(0.0, 0.0, kArrowLift_m);
  const viz::Rgba tint{c.r + (1.0F - c.r) * kHeadingTint, c.g + (1.0F - c.g) * kHeadingTint,
                       c.b + (1.0F - c.b) * kHeadingTint, 1.0F};
  b.arrow(name + "/heading", arrow_W, viz::headingEnd_W(arrow_W, yaw_rad, cfg.heading_length_m), tint);

  std::string label = name;
  if (d.state) {
    label = viz::droneLabel(name, d.state->mode_name, d.state->battery_percent, d.state->link_state);
    if (!d.state->hold_reason.empty() && d.state->mode == ControllerState::TRACK) {
      label += "\nhold: " + d.state->hold_reason;
    }
    const auto draw = [&](const geometry_msgs::Vector3& v, const viz::Rgba& colour) {
      if (const auto end = viz::vectorArrowEnd_W(arrow_W, vec(v), cfg.vector_scale_s, cfg.min_vector_mps)) {
        b.arrow(name + "/vectors", arrow_W, *end, colour);
      }
    };
    draw(d.state->v_attractive, viz::attractiveColour());
    draw(d.state->v_repulsive, viz::repulsiveColour());
    draw(d.state->v_command, viz::commandColour());
    if (d.state->mode == ControllerState::TRACK && vec(d.state->goal).allFinite()) {
      Marker& goal = b.add(name + "/goal", Marker::SPHERE, c, 0.6F);
      goal.pose.position = d.state->goal;
      goal.scale.x = goal.scale.y = goal.scale.z = kGoalDiameter_m;
    }
  }
  b.text(name + "/label", p_W + Eigen::Vector3d(0.0, 0.0, kLabelLift_m), label, cfg.label_height_m);
  b.strip(name + "/trail", d.trail.points(), c, 0.7F);

  if (d.obstacles && !d.obstacles->obstacles.empty()) {
    Marker& rays = b.add(name + "/rays", Marker::LINE_LIST, viz::repulsiveColour(), 0.6F);
    rays.scale.x = kRayWidth_m;
    for (const auto& o : d.obstacles->obstacles) {
      if (vec(o.nearest_point).allFinite()) {
        rays.points.push_back(point(p_W));
        rays.points.push_back(o.nearest_point);
      }
    }
  }
}

void addObstacleShape(Builder& b, const BodyState& body) {
  int type = -1;
  Eigen::Vector3d scale = Eigen::Vector3d::Zero();
  const auto& dim = body.dimensions;
  if (body.shape == "sphere" && dim.size() >= 1) {
    type = Marker::SPHERE;
    scale.setConstant(2.0 * dim[0]);
  } else if (body.shape == "box" && dim.size() >= 3) {
    type = Marker::CUBE;
    scale = Eigen::Vector3d(dim[0], dim[1], dim[2]);
  } else if (body.shape == "cylinder" && dim.size() >= 2) {
    type = Marker::CYLINDER;
    scale = Eigen::Vector3d(2.0 * dim[0], 2.0 * dim[0], dim[1]);
  }
  if (type < 0 || !scale.allFinite() || (scale.array() <= 0.0).any()) {
    return;  // shapeless or malformed: nothing honest to draw
  }
  scale = (scale.array() - kObstacleInset_m).max(0.5 * scale.array());
  Marker& m = b.add("obstacles", type, viz::obstacleColour());
  m.pose = body.pose;
  m.scale.x = scale.x();
  m.scale.y = scale.y();
  m.scale.z = scale.z();
}

}  // namespace

void addToTrail(DroneScene& drone, const nav_msgs::Odometry& odom) {
  drone.trail.add(odom.header.stamp.toSec(), vec(odom.pose.pose.position));
}

visualization_msgs::MarkerArray buildSceneMarkers(const Scene& scene, const viz::VisualizationConfig& cfg,
                                                  const std::string& frame_id, const ros::Time& stamp) {
  Builder b(frame_id, stamp);
  for (const auto& [name, drone] : scene.drones) {
    addDrone(b, name, drone, cfg);
  }
  if (scene.bodies) {
    for (const auto& body : scene.bodies->bodies) {
      const Eigen::Vector3d p_W = vec(body.pose.position);
      if (!p_W.allFinite()) {
        continue;
      }
      if (body.role == BodyState::ROLE_TARGET) {
        Marker& t = b.add("targets", Marker::SPHERE, viz::targetColour(), body.stale ? 0.4F : 1.0F);
        t.pose.position = body.pose.position;
        t.scale.x = t.scale.y = t.scale.z = 2.0 * cfg.target_radius_m;
        b.strip("standoff", viz::horizontalCircle_W(p_W, cfg.standoff_radius_m, cfg.circle_segments),
                viz::targetColour(), 0.8F);
        b.text("targets", p_W + Eigen::Vector3d(0.0, 0.0, kLabelLift_m),
               body.name + (body.stale ? " (stale)" : ""), cfg.label_height_m);
        const auto trail = scene.target_trails.find(body.name);
        if (trail != scene.target_trails.end()) {
          b.strip("target_trails", trail->second.points(), viz::targetColour(), 0.5F);
        }
      } else if (body.role == BodyState::ROLE_OBSTACLE) {
        addObstacleShape(b, body);
      }
    }
  }
  return b.take();
}

}  // namespace pf_tracker
