// Description of the motion-capture bodies (drones, targets, obstacles), loaded from one YAML list
// shared by MocapNodelet, mocap_sim and target_sim. Format (config/bodies_example.yaml):
//
//   bodies:
//     - name: drone1          # topic namespace: /drone1/odom          (required, [A-Za-z_][A-Za-z0-9_]*)
//       frame: drone1         # tf child frame published by the mocap  (default: name)
//       role: drone           # drone | target | obstacle              (required)
//       pose_topic: ""        # optional geometry_msgs/PoseStamped input instead of tf
//     - name: pillar
//       role: obstacle
//       shape: cylinder       # obstacles: sphere [r] | box [x,y,z] | cylinder [r,h]  [m]
//       dimensions: [0.15, 2.0]
//       trajectory: {...}     # only read by target_sim (see trajectory.hpp)
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pf_tracker {

enum class BodyRole : std::uint8_t { kDrone = 0, kTarget = 1, kObstacle = 2 };  // == BodyState.ROLE_*

/// Throws std::invalid_argument for anything but "drone", "target", "obstacle".
BodyRole parseBodyRole(const std::string& s);
const char* toString(BodyRole r);

struct BodyConfig {
  std::string name;                ///< body name (topic namespace)
  std::string frame;               ///< tf child frame of world -> body
  BodyRole role = BodyRole::kTarget;
  std::string shape;               ///< "", "sphere", "box" or "cylinder"
  std::vector<double> dimensions;  ///< sphere [r], box [x,y,z], cylinder [r,h] [m]
  std::string pose_topic;          ///< optional PoseStamped input; empty = tf only
  YAML::Node trajectory;           ///< raw trajectory description (target_sim); IsNull() when absent
  /// Throws std::invalid_argument naming the body and the bad field.
  void validate() const;
};

/// Parses the `bodies:` list of a YAML document. Throws std::invalid_argument (with the body index or
/// name and field) on a missing or malformed entry, an unknown key, or a duplicate name or frame.
std::vector<BodyConfig> parseBodies(const YAML::Node& root);

/// Loads a YAML file and parses it with parseBodies. Throws std::invalid_argument naming the path when
/// the file is missing or not YAML.
std::vector<BodyConfig> loadBodiesFile(const std::string& path);

}  // namespace pf_tracker
