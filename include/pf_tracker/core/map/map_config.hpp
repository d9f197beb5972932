// Configuration of the obstacle map: octomap layers with poses, primitive obstacles, the distance
// field's range and the query's clustering. Pure C++ (yaml-cpp), no ROS.
#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace pf_tracker {

/// Geometry of a primitive obstacle, a moving body or a drone hull (in its own frame, centred).
struct Shape {
  enum class Type { Sphere, Box, Cylinder };
  Type type = Type::Sphere;
  /// Sphere: (radius, -, -); box: full extents (x, y, z); cylinder: (radius, height, -), axis = z [m].
  Eigen::Vector3d size = Eigen::Vector3d(0.3, 0.0, 0.0);

  static Shape sphere(double radius_m);
  static Shape box(double x_m, double y_m, double z_m);
  static Shape cylinder(double radius_m, double height_m);
  /// From the BodyState/YAML form: name "sphere"|"box"|"cylinder" and its dimensions [m].
  /// Throws std::invalid_argument naming `field` on an unknown name or a wrong dimension count.
  static Shape fromName(const std::string& name, const std::vector<double>& dimensions,
                        const std::string& field = "shape");

  /// Radius of the smallest centred sphere containing the shape [m].
  double boundingRadius() const;
  std::string typeName() const;
  /// Throws std::invalid_argument naming `field` unless every used dimension is finite and > 0.
  void validate(const std::string& field) const;
};

/// One OctoMap file placed in the world: T_W_M maps map coordinates into the world frame.
struct OctomapSource {
  std::string file;  ///< path to a .bt or .ot file (absolute, or resolved against the YAML's folder)
  std::string name;  ///< layer name used in obstacle ids ("octomap:<name>:...")
  Eigen::Isometry3d T_W_M = Eigen::Isometry3d::Identity();
};

/// A primitive obstacle with a pose and a constant velocity (world frame).
struct PrimitiveObstacle {
  std::string id;
  Shape shape;
  Eigen::Isometry3d T_W_O = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
  void validate() const;
};

/// How the nearest distinct obstacles are found; see doc/readme/map.md.
struct MapQueryConfig {
  /// Octomap obstacles are seen up to this distance from the hull centre (the query also stops at
  /// influence radius + hull radius); incremental updates propagate this far [m].
  double max_range_m = 2.5;
  /// The distance field covers each map's occupied bounding box plus this margin [m]. Inside it the
  /// nearest voxel is exact; a drone farther outside gets the nearest voxel of the closest boundary cells
  /// (a true voxel, so the clearance can only be over-estimated, by at most the distance beyond the margin).
  double field_padding_m = 1.0;
  /// Two octomap contacts of one connected component whose normals differ by less than this are one
  /// obstacle (one wall is one obstacle; a wall and the floor, or two facing walls, are two) [deg].
  double separation_angle_deg = 50.0;
  /// At most this many obstacles are returned per query, nearest first.
  int max_obstacles = 8;
  void validate() const;
};

struct MapConfig {
  std::vector<OctomapSource> octomaps;
  std::vector<PrimitiveObstacle> primitives;
  MapQueryConfig query;
  void validate() const;
};

/// Pose from YAML {xyz: [x, y, z], rpy: [roll, pitch, yaw]} (both optional; radians).
/// Parses a YAML map config (see config/map_paper_lab.yaml). Relative octomap paths are resolved
/// against base_dir. Throws std::invalid_argument naming the bad field (e.g. "primitives[2].shape").
MapConfig parseMapConfig(const std::string& yaml_text, const std::string& base_dir);

/// Reads and parses a YAML file; relative octomap paths are resolved against the file's folder.
/// Throws std::runtime_error naming the file if it cannot be read, std::invalid_argument on bad content.
MapConfig loadMapConfig(const std::string& yaml_file);

/// Pose from xyz [m] and roll-pitch-yaw (extrinsic x-y-z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll)) [rad].
Eigen::Isometry3d poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

}  // namespace pf_tracker
