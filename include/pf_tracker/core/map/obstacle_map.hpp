// The obstacle map: static OctoMap layers (each with a pose and its own distance field), primitive
// obstacles (sphere, box, cylinder) with pose and velocity, and moving bodies from motion capture.
// query() returns, for one drone hull, the nearest DISTINCT obstacles with clearance, normal,
// nearest point, velocity and id. Pure C++ (Eigen, OctoMap, FCL), no ROS. Not thread-safe: callers
// serialise access (the nodelet uses one mutex).
#pragma once

#include "pf_tracker/core/map/distance_field.hpp"
#include "pf_tracker/core/map/map_config.hpp"

#include <Eigen/Geometry>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace octomap {
class OcTree;
}

namespace pf_tracker {

/// One obstacle near the drone, world frame W.
struct ObstacleInfo {
  enum class Source { Octomap, Primitive, Body };
  std::string id;  ///< "octomap:<layer>:c<component>[:<axis>]", "<primitive id>", "body:<name>"
  Source source = Source::Octomap;
  double clearance_m = 0.0;  ///< hull surface to obstacle surface [m]; negative when penetrating
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  ///< unit, from the obstacle toward the drone
  Eigen::Vector3d nearest_point_W = Eigen::Vector3d::Zero();  ///< on the obstacle's surface [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();       ///< obstacle velocity [m/s]
};

/// A mocap-tracked body seen as an obstacle (another drone, a tracked box...).
struct MovingBody {
  std::string name;
  Shape shape;
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s]
};

/// Signed distance from p_W to the surface of shape s placed at T_W_S (negative inside), exact for
/// all three shapes. q_W: nearest surface point; n_W: unit outward normal (toward p_W). Either may be null.
double pointToShape(const Shape& s, const Eigen::Isometry3d& T_W_S, const Eigen::Vector3d& p_W, Eigen::Vector3d* q_W,
                    Eigen::Vector3d* n_W);

/// Exact distance between two shapes [m] with the nearest points (world frame). Spheres against
/// anything are analytic; other pairs use FCL (GJK). Negative or zero when they touch/penetrate.
double shapeDistance(const Shape& a, const Eigen::Isometry3d& T_W_A, const Shape& b, const Eigen::Isometry3d& T_W_B,
                     Eigen::Vector3d* point_on_a_W, Eigen::Vector3d* point_on_b_W);

/// Loads a .bt (binary) or .ot (full) OctoMap file. Throws std::runtime_error naming the file when it
/// is missing, unreadable, or not an occupancy OcTree.
std::shared_ptr<octomap::OcTree> readOctomapFile(const std::string& file);

class ObstacleMap {
 public:
  struct Layer {
    std::string name;
    std::string file;  ///< "" when added from memory
    Eigen::Isometry3d T_W_M = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d T_M_W = Eigen::Isometry3d::Identity();
    std::shared_ptr<octomap::OcTree> tree;
    DistanceField field;
  };

  explicit ObstacleMap(const MapQueryConfig& config = MapQueryConfig());
  ~ObstacleMap();
  ObstacleMap(ObstacleMap&&) noexcept;
  ObstacleMap& operator=(ObstacleMap&&) noexcept;

  /// Loads every octomap and primitive of the config. Throws like loadOctomap/addPrimitive.
  static ObstacleMap fromConfig(const MapConfig& config);

  const MapQueryConfig& config() const { return config_; }

  // ---- static layers ----
  /// Loads a .bt/.ot file as a layer placed at T_W_M and builds its distance field. A layer with the
  /// same name is replaced. Throws std::runtime_error naming the file (missing, unreadable, not an OcTree).
  void loadOctomap(const std::string& file, const std::string& name, const Eigen::Isometry3d& T_W_M);
  /// Same from a tree in memory (shared, not copied; later point insertions update it).
  void addOctree(std::shared_ptr<octomap::OcTree> tree, const std::string& name, const Eigen::Isometry3d& T_W_M);
  /// An empty layer covering [min_M, max_M] (map frame) for point-cloud insertion.
  void addEmptyLayer(const std::string& name, const Eigen::Isometry3d& T_W_M, const Eigen::Vector3d& min_M,
                     const Eigen::Vector3d& max_M, double resolution_m);
  bool removeLayer(const std::string& name);
  const std::vector<Layer>& layers() const { return layers_; }

  /// Marks each world point occupied (certain: the tree node is set to the clamping maximum) in the first
  /// layer whose grid contains it; tree and field are updated incrementally (face-neighbour wavefront up to
  /// max_range_m). Non-finite points are rejected. Returns how many points were not inserted.
  std::size_t insertPointCloud(const std::vector<Eigen::Vector3d>& points_W);

  // ---- primitives ----
  /// Throws std::invalid_argument on a bad primitive or an id already in use.
  void addPrimitive(const PrimitiveObstacle& primitive);
  /// Throws std::out_of_range for an unknown id, std::invalid_argument for a non-finite pose/velocity.
  void movePrimitive(const std::string& id, const Eigen::Isometry3d& T_W_O, const Eigen::Vector3d& velocity_W);
  bool removePrimitive(const std::string& id);
  const std::map<std::string, PrimitiveObstacle>& primitives() const { return primitives_; }

  // ---- moving bodies ----
  /// Adds or updates a body. Throws std::invalid_argument on a bad shape or non-finite state.
  void setBody(const MovingBody& body);
  bool removeBody(const std::string& name);
  /// Replaces every body.
  void setBodies(const std::vector<MovingBody>& bodies);
  const std::map<std::string, MovingBody>& bodies() const { return bodies_; }

  /// The nearest distinct obstacles to a drone hull at T_W_D, nearest first, at most
  /// config.max_obstacles, each with clearance <= influence_radius_m. The body named exclude_body (the
  /// drone itself) is ignored. Octomap obstacles are seen up to config.max_range_m from the hull centre.
  /// Throws std::invalid_argument on a non-finite pose, bad hull or negative radius.
  std::vector<ObstacleInfo> query(const Eigen::Isometry3d& T_W_D, const Shape& hull, double influence_radius_m,
                                  const std::string& exclude_body = "") const;

  /// The single nearest occupied voxel over all layers from a point (hull radius 0). False when no
  /// voxel is within the field. For benchmarks and tests.
  bool nearestVoxel(const Eigen::Vector3d& p_W, ObstacleInfo* out) const;

  /// Occupied voxel centres of every layer in the world frame, with each layer's resolution.
  void occupiedVoxels(std::vector<Eigen::Vector3d>* centers_W, std::vector<double>* resolution_m) const;

 private:
  void queryLayer(const Layer& layer, const Eigen::Isometry3d& T_W_D, const Shape& hull, double range_m,
                  double influence_radius_m, std::vector<ObstacleInfo>* out) const;
  Layer* findLayer(const std::string& name);

  MapQueryConfig config_;
  std::vector<Layer> layers_;
  std::map<std::string, PrimitiveObstacle> primitives_;
  std::map<std::string, MovingBody> bodies_;
};

/// Refuses, with the reason (std::invalid_argument), a primitive no lab would mean to add: one larger
/// than max_extent_m across (e.g. a 10^9 m box), or one that would contain or touch a drone hull
/// (radius hull_radius_m) at its last known position in drones_W. Run before addPrimitive() by the
/// map nodelet's add/move services, so nothing is half-added.
void checkPrimitivePlausible(const PrimitiveObstacle& primitive, const std::map<std::string, Eigen::Vector3d>& drones_W,
                             double hull_radius_m, double max_extent_m);

}  // namespace pf_tracker
