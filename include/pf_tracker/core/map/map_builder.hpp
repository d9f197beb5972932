// Builds a small OctoMap from solid primitives (boxes, cylinders, spheres, walls), for tests and the
// paper's scenes (the make_map tool). Pure C++, no ROS.
#pragma once

#include "pf_tracker/core/map/map_config.hpp"

#include <memory>
#include <string>
#include <vector>

namespace octomap {
class OcTree;
}

namespace pf_tracker {

struct MapSolid {
  Shape shape;
  Eigen::Isometry3d T_W_S = Eigen::Isometry3d::Identity();
};

struct MapBuilderSpec {
  double resolution_m = 0.1;
  std::vector<MapSolid> solids;
  void validate() const;
};

/// A vertical wall from (x0, y0) to (x1, y1) [m] of the given height and thickness standing on base_z.
MapSolid wallSolid(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double height_m, double thickness_m,
                   double base_z_m = 0.0);

/// YAML: {resolution: 0.1, solids: [{type: box, size: [x,y,z], pose: {xyz, rpy}},
/// {type: cylinder, radius: r, height: h, pose: ...}, {type: sphere, radius: r, pose: ...},
/// {type: wall, from: [x,y], to: [x,y], height: h, thickness: t, base_z: z}]}.
/// Throws std::invalid_argument naming the bad field (e.g. "solids[1].size").
MapBuilderSpec parseMapBuilderSpec(const std::string& yaml_text);
/// Throws std::runtime_error naming the file if it cannot be read.
MapBuilderSpec loadMapBuilderSpec(const std::string& yaml_file);

/// A voxel is occupied when its centre lies inside a solid (make solids at least one voxel thick).
std::shared_ptr<octomap::OcTree> buildOctree(const MapBuilderSpec& spec);

/// Writes a .bt file; throws std::runtime_error naming the file on failure.
void writeOctomapBinary(octomap::OcTree& tree, const std::string& file);

}  // namespace pf_tracker
