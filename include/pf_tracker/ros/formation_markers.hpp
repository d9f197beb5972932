// The formations as rviz markers (FormationNodelet's /formation/markers): every slot as a sphere in its
// holder's colour (grey when empty), a label "<formation>/<slot>: <drone>" under it, a line from each
// drone to its slot, and the ring. Header-only glue: core Formation -> visualization_msgs.
#pragma once

#include "pf_tracker/core/fleet/formation.hpp"
#include "pf_tracker/core/viz/viz_geometry.hpp"

#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pf_tracker {
namespace formation_markers {

constexpr double kSlotDiameter_m = 0.35;  // cosmetic
constexpr double kLabelDrop_m = 0.35;     // under the slot: the drone's own label is above it
constexpr int kRingPoints = 72;

inline geometry_msgs::Point point(const Eigen::Vector3d& p) {
  geometry_msgs::Point g;
  g.x = p.x();
  g.y = p.y();
  g.z = p.z();
  return g;
}

/// colour_index(drone) -> the drone's index in viz::droneColour (the scene's colours).
inline visualization_msgs::MarkerArray build(const std::vector<const Formation*>& formations,
                                             const std::map<std::string, Eigen::Vector3d>& positions_W,
                                             const std::string& frame_id, const ros::Time& stamp,
                                             const std::function<std::size_t(const std::string&)>& colour_index) {
  visualization_msgs::MarkerArray array;
  int id = 0;
  auto marker = [&](const std::string& ns, int type) {
    visualization_msgs::Marker mk;
    mk.header.frame_id = frame_id;
    mk.header.stamp = stamp;
    mk.ns = ns;
    mk.id = id++;
    mk.type = type;
    mk.pose.orientation.w = 1.0;
    mk.lifetime = ros::Duration(1.0);
    return mk;
  };
  for (const Formation* f : formations) {
    if (!f->geometry().valid()) continue;
    const std::vector<SlotState> slots = f->allSlots();
    std::vector<int> holder(slots.size(), -1);
    if (f->assigned()) {
      for (std::size_t k = 0; k < f->assignment().size(); ++k) holder[f->assignment()[k]] = static_cast<int>(k);
    }
    for (std::size_t j = 0; j < slots.size(); ++j) {
      const std::string name = holder[j] >= 0 ? f->members()[holder[j]] : "";
      const viz::Rgba c = holder[j] >= 0 ? viz::droneColour(colour_index(name)) : viz::Rgba{0.6F, 0.6F, 0.6F, 0.8F};
      visualization_msgs::Marker s = marker("formation_slots", visualization_msgs::Marker::SPHERE);
      s.pose.position = point(slots[j].position_W);
      s.scale.x = s.scale.y = s.scale.z = kSlotDiameter_m;
      s.color.r = c.r;
      s.color.g = c.g;
      s.color.b = c.b;
      s.color.a = 0.45F;
      array.markers.push_back(s);
      visualization_msgs::Marker t = marker("formation_labels", visualization_msgs::Marker::TEXT_VIEW_FACING);
      t.pose.position = point(slots[j].position_W - Eigen::Vector3d(0, 0, kLabelDrop_m));
      t.scale.z = 0.16;
      t.color.r = t.color.g = t.color.b = t.color.a = 1.0F;
      t.text = f->config().name + "/" + std::to_string(j) + (name.empty() ? " (empty)" : ": " + name);
      array.markers.push_back(t);
      const auto pos = positions_W.find(name);
      if (!name.empty() && pos != positions_W.end()) {
        visualization_msgs::Marker l = marker("formation_links", visualization_msgs::Marker::LINE_LIST);
        l.scale.x = 0.02;
        l.color.r = c.r;
        l.color.g = c.g;
        l.color.b = c.b;
        l.color.a = 0.9F;
        l.points = {point(pos->second), point(slots[j].position_W)};
        array.markers.push_back(l);
      }
    }
    if (!slots.empty()) {  // the ring at the default radius, at the first slot's height
      const Eigen::Vector3d& centre = f->geometry().targetPositionW();
      visualization_msgs::Marker r = marker("formation_ring", visualization_msgs::Marker::LINE_STRIP);
      r.scale.x = 0.015;
      r.color.r = r.color.g = r.color.b = 0.8F;
      r.color.a = 0.6F;
      for (int k = 0; k <= kRingPoints; ++k) {
        const double a = 2.0 * M_PI * k / kRingPoints;
        r.points.push_back(point(Eigen::Vector3d(centre.x() + f->config().radius_m * std::cos(a),
                                                 centre.y() + f->config().radius_m * std::sin(a),
                                                 slots[0].position_W.z())));
      }
      array.markers.push_back(r);
    }
  }
  return array;
}

}  // namespace formation_markers
}  // namespace pf_tracker
