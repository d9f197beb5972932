// Internal YAML helpers shared by the map config loader and the map tool (not installed).
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace pf_tracker {
namespace map_yaml {

/// Reads a sequence of numbers; throws std::invalid_argument naming field unless it has `count`
/// finite entries (count < 0: any length).
std::vector<double> numbers(const YAML::Node& node, const std::string& field, int count);
Eigen::Vector3d vector3(const YAML::Node& node, const std::string& field);
/// {xyz: [...], rpy: [...]}; a missing node is the identity.
Eigen::Isometry3d pose(const YAML::Node& node, const std::string& field);
double number(const YAML::Node& node, const std::string& field);
std::string text(const YAML::Node& node, const std::string& field);
/// Parses the whole text, turning a yaml-cpp syntax error into std::invalid_argument naming `what`.
YAML::Node parse(const std::string& yaml_text, const std::string& what);
/// Reads a whole file; throws std::runtime_error naming the file when it cannot be read.
std::string readFile(const std::string& path, const std::string& what);

}  // namespace map_yaml
}  // namespace pf_tracker
