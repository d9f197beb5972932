#include "pf_tracker/core/map/map_builder.hpp"

#include "map_yaml.hpp"
#include "pf_tracker/core/map/obstacle_map.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <octomap/OcTree.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace pf_tracker {

void MapBuilderSpec::validate() const {
  requirePositive("resolution", resolution_m);
  for (std::size_t i = 0; i < solids.size(); ++i) solids[i].shape.validate("solids[" + std::to_string(i) + "]");
}

MapSolid wallSolid(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double height_m, double thickness_m,
                   double base_z_m) {
  const Eigen::Vector2d d = to - from;
  const double length = d.norm();
  requirePositive("wall length", length);
  MapSolid s;
  s.shape = Shape::box(length, thickness_m, height_m);
  const Eigen::Vector2d mid = 0.5 * (from + to);
  s.T_W_S = poseFromXyzRpy(Eigen::Vector3d(mid.x(), mid.y(), base_z_m + 0.5 * height_m),
                           Eigen::Vector3d(0.0, 0.0, std::atan2(d.y(), d.x())));
  return s;
}

MapBuilderSpec parseMapBuilderSpec(const std::string& yaml_text) {
  const YAML::Node root = map_yaml::parse(yaml_text, "map spec");
  MapBuilderSpec spec;
  if (root["resolution"]) spec.resolution_m = map_yaml::number(root["resolution"], "resolution");
  const YAML::Node solids = root["solids"];
  if (!solids || !solids.IsSequence()) throw std::invalid_argument("solids must be a list");
  for (std::size_t i = 0; i < solids.size(); ++i) {
    const YAML::Node n = solids[i];
    const std::string f = "solids[" + std::to_string(i) + "]";
    const std::string type = map_yaml::text(n["type"], f + ".type");
    MapSolid s;
    if (type == "wall") {
      const auto a = map_yaml::numbers(n["from"], f + ".from", 2);
      const auto b = map_yaml::numbers(n["to"], f + ".to", 2);
      const double h = map_yaml::number(n["height"], f + ".height");
      const double t = map_yaml::number(n["thickness"], f + ".thickness");
      const double z = n["base_z"] ? map_yaml::number(n["base_z"], f + ".base_z") : 0.0;
      requirePositive(f + ".height", h);
      requirePositive(f + ".thickness", t);
      try {
        s = wallSolid({a[0], a[1]}, {b[0], b[1]}, h, t, z);
      } catch (const std::invalid_argument&) {
        throw std::invalid_argument(f + ": from and to must differ");
      }
    } else {
      if (type == "box") {
        const auto v = map_yaml::numbers(n["size"], f + ".size", 3);
        s.shape = Shape::box(v[0], v[1], v[2]);
      } else if (type == "cylinder") {
        s.shape = Shape::cylinder(map_yaml::number(n["radius"], f + ".radius"),
                                  map_yaml::number(n["height"], f + ".height"));
      } else if (type == "sphere") {
        s.shape = Shape::sphere(map_yaml::number(n["radius"], f + ".radius"));
      } else {
        throw std::invalid_argument(f + ".type must be box, cylinder, sphere or wall, got '" + type + "'");
      }
      s.shape.validate(f);
      s.T_W_S = map_yaml::pose(n["pose"], f + ".pose");
    }
    spec.solids.push_back(s);
  }
  spec.validate();
  return spec;
}

MapBuilderSpec loadMapBuilderSpec(const std::string& yaml_file) {
  const std::string text = map_yaml::readFile(yaml_file, "map spec file");
  try {
    return parseMapBuilderSpec(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("map spec '" + yaml_file + "': " + e.what());
  }
}

std::shared_ptr<octomap::OcTree> buildOctree(const MapBuilderSpec& spec) {
  spec.validate();
  auto tree = std::make_shared<octomap::OcTree>(spec.resolution_m);
  const double res = spec.resolution_m;
  for (const auto& solid : spec.solids) {
    const double r = solid.shape.boundingRadius();
    const Eigen::Vector3d c = solid.T_W_S.translation();
    const octomap::OcTreeKey lo = tree->coordToKey(c.x() - r, c.y() - r, c.z() - r);
    const octomap::OcTreeKey hi = tree->coordToKey(c.x() + r, c.y() + r, c.z() + r);
    for (unsigned kz = lo[2]; kz <= hi[2]; ++kz)
      for (unsigned ky = lo[1]; ky <= hi[1]; ++ky)
        for (unsigned kx = lo[0]; kx <= hi[0]; ++kx) {
          const octomap::OcTreeKey key(kx, ky, kz);
          const octomap::point3d p = tree->keyToCoord(key);
          if (pointToShape(solid.shape, solid.T_W_S, Eigen::Vector3d(p.x(), p.y(), p.z()), nullptr, nullptr) <=
              1e-9 * res) {
            tree->updateNode(key, true, true);
          }
        }
  }
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

void writeOctomapBinary(octomap::OcTree& tree, const std::string& file) {
  std::ofstream out(file, std::ios::binary);
  if (!out || !tree.writeBinary(out)) throw std::runtime_error("cannot write octomap file '" + file + "'");
}

}  // namespace pf_tracker
