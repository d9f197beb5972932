// ROS side of the rviz scene: the latest messages of every drone and body, turned into one MarkerArray.
// Geometry comes from pf_tracker/core/viz/viz_geometry.hpp; this file only fills marker messages.
#pragma once

#include "pf_tracker/core/viz/viz_geometry.hpp"

#include <nav_msgs/Odometry.h>
#include <pf_tracker/BodyArray.h>
#include <pf_tracker/ControllerState.h>
#include <pf_tracker/ObstacleArray.h>
#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pf_tracker {

/// Everything known about one drone; fields stay empty until their first message.
struct DroneScene {
  std::size_t colour_index = 0;
  std::optional<nav_msgs::Odometry> odom;
  std::optional<ControllerState> state;
  std::optional<ObstacleArray> obstacles;
  viz::Trail trail;
  explicit DroneScene(const viz::VisualizationConfig& cfg)
      : trail(cfg.trail_horizon_s, cfg.trail_min_spacing_m, cfg.trail_max_points) {}
};

/// The scene: drones by name plus the mocap body array (targets and obstacle shapes).
struct Scene {
  std::map<std::string, DroneScene> drones;
  std::optional<BodyArray> bodies;
  std::map<std::string, viz::Trail> target_trails;
};

/// Builds the full marker set (a DELETEALL first, so vanished bodies disappear) in frame_id.
/// Namespaces: "<drone>/body", "<drone>/heading", "<drone>/label", "<drone>/vectors",
/// "<drone>/goal", "<drone>/trail", "<drone>/rays", "targets", "standoff", "target_trails",
/// "obstacles"; rviz's namespace check boxes switch each on and off.
visualization_msgs::MarkerArray buildSceneMarkers(const Scene& scene, const viz::VisualizationConfig& cfg,
                                                  const std::string& frame_id, const ros::Time& stamp);

/// Appends an odometry sample to the drone's trail (invalid samples are counted by the trail).
void addToTrail(DroneScene& drone, const nav_msgs::Odometry& odom);

}  // namespace pf_tracker
