#include "pf_tracker/core/viz/viz_geometry.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pf_tracker::viz {
namespace {

constexpr double kTwoPi = 6.283185307179586;
/// A quaternion whose norm is further than this from 1 is rejected rather than normalised silently.
constexpr double kQuaternionNormTolerance = 0.1;

// Hues chosen to stay apart from each other and from the target (green) and obstacle (orange-red)
// colours under rviz's lighting. Target and obstacle use target_sim's drag-marker colours, so a
// simulated body looks the same whether its drag handle or only our marker is drawn.
constexpr std::array<Rgba, 5> kDronePalette{{
    {0.10F, 0.35F, 1.00F, 1.0F},  // blue
    {0.60F, 0.20F, 0.95F, 1.0F},  // purple
    {0.00F, 0.80F, 0.85F, 1.0F},  // cyan
    {0.95F, 0.30F, 0.75F, 1.0F},  // pink
    {0.95F, 0.85F, 0.10F, 1.0F},  // yellow
}};

}  // namespace

Rgba droneColour(std::size_t index) { return kDronePalette.at(index % kDronePalette.size()); }
std::size_t droneColourCount() { return kDronePalette.size(); }

Rgba targetColour() { return {0.10F, 0.80F, 0.10F, 1.0F}; }
Rgba obstacleColour() { return {0.90F, 0.30F, 0.10F, 0.9F}; }
Rgba attractiveColour() { return {0.70F, 1.00F, 0.10F, 1.0F}; }
Rgba repulsiveColour() { return {1.00F, 0.10F, 0.10F, 1.0F}; }
Rgba commandColour() { return {1.00F, 1.00F, 1.00F, 1.0F}; }

void VisualizationConfig::validate() const {
  requirePositive("hull_radius_m", hull_radius_m);
  requirePositive("standoff_radius_m", standoff_radius_m);
  requirePositive("target_radius_m", target_radius_m);
  requirePositive("heading_length_m", heading_length_m);
  requirePositive("vector_scale_s", vector_scale_s);
  requireNonNegative("min_vector_mps", min_vector_mps);
  requirePositive("trail_horizon_s", trail_horizon_s);
  requireNonNegative("trail_min_spacing_m", trail_min_spacing_m);
  if (trail_max_points < 2) {
    throw std::invalid_argument("trail_max_points must be >= 2, got " + std::to_string(trail_max_points));
  }
  requirePositive("label_height_m", label_height_m);
  requireInRange("publish_rate_hz", publish_rate_hz, 0.1, 100.0);
  if (circle_segments < 3) {
    throw std::invalid_argument("circle_segments must be >= 3, got " + std::to_string(circle_segments));
  }
}

std::vector<Eigen::Vector3d> horizontalCircle_W(const Eigen::Vector3d& centre_W, double radius_m, int segments) {
  requireFinite("circle centre_W", centre_W);
  requirePositive("circle radius_m", radius_m);
  if (segments < 3) {
    throw std::invalid_argument("circle segments must be >= 3, got " + std::to_string(segments));
  }
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<std::size_t>(segments) + 1);
  for (int i = 0; i <= segments; ++i) {
    // i == segments repeats angle 0 exactly so the strip closes without a gap.
    const double angle = (i == segments) ? 0.0 : kTwoPi * i / segments;
    points.emplace_back(centre_W + radius_m * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0));
  }
  return points;
}

std::optional<Eigen::Vector3d> vectorArrowEnd_W(const Eigen::Vector3d& start_W, const Eigen::Vector3d& v_W,
                                                double scale_s, double min_mps) {
  if (!start_W.allFinite() || !v_W.allFinite() || !std::isfinite(scale_s)) {
    return std::nullopt;
  }
  if (v_W.norm() < min_mps || v_W.norm() == 0.0) {
    return std::nullopt;
  }
  return start_W + scale_s * v_W;
}

Eigen::Vector3d headingEnd_W(const Eigen::Vector3d& position_W, double yaw_rad, double length_m) {
  return position_W + length_m * Eigen::Vector3d(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
}

double yawOf(double w, double x, double y, double z) {
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    throw std::invalid_argument("orientation must be a unit quaternion, norm is " + std::to_string(norm));
  }
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

std::string droneLabel(const std::string& name, const std::string& mode_name, double battery_percent,
                       const std::string& link_state) {
  std::string battery = "?";
  if (std::isfinite(battery_percent) && battery_percent >= 0.0) {
    char buffer[16];
    std::snprintf(buffer, sizeof(buffer), "%.0f %%", std::min(battery_percent, 100.0));
    battery = buffer;
  }
  std::string label = name + "\n" + (mode_name.empty() ? std::string("?") : mode_name) + "  " + battery;
  if (!link_state.empty() && link_state != "OK") {
    label += "\n" + link_state;
  }
  return label;
}

Trail::Trail(double horizon_s, double min_spacing_m, std::size_t max_points)
    : horizon_s_(horizon_s), min_spacing_m_(min_spacing_m), max_points_(max_points) {
  requirePositive("trail horizon_s", horizon_s);
  requireNonNegative("trail min_spacing_m", min_spacing_m);
  if (max_points < 2) {
    throw std::invalid_argument("trail max_points must be >= 2, got " + std::to_string(max_points));
  }
}

void Trail::add(double stamp_s, const Eigen::Vector3d& position_W) {
  if (!std::isfinite(stamp_s) || !position_W.allFinite()) {
    ++rejected_;
    return;
  }
  if (!samples_.empty() && stamp_s < samples_.back().stamp_s) {
    samples_.clear();  // time went backwards: a new run, not a jump in the old one
  }
  while (!samples_.empty() && samples_.front().stamp_s < stamp_s - horizon_s_) {
    samples_.pop_front();
  }
  if (!samples_.empty() && (position_W - samples_.back().position_W).norm() < min_spacing_m_) {
    return;
  }
  samples_.push_back({stamp_s, position_W});
  while (samples_.size() > max_points_) {
    samples_.pop_front();
  }
}

std::vector<Eigen::Vector3d> Trail::points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(samples_.size());
  for (const auto& s : samples_) {
    out.push_back(s.position_W);
  }
  return out;
}

std::vector<std::string> dronesFromTopics(const std::vector<std::string>& topics, const std::string& suffix) {
  std::vector<std::string> names;
  const std::string tail = "/" + suffix;
  for (const auto& topic : topics) {
    if (topic.size() <= tail.size() + 1 || topic.front() != '/') {
      continue;
    }
    if (topic.compare(topic.size() - tail.size(), tail.size(), tail) != 0) {
      continue;
    }
    const std::string name = topic.substr(1, topic.size() - tail.size() - 1);
    if (!name.empty() && name.back() != '/') {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

}  // namespace pf_tracker::viz
