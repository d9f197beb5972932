// Geometry and bookkeeping behind the rviz scene (no ROS): per-drone colours, circles, arrows, trails,
// labels and fleet discovery from topic names. The VisualizationNodelet only turns these into markers.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace pf_tracker::viz {

/// A colour with components in [0, 1].
struct Rgba {
  float r = 1.0F;
  float g = 1.0F;
  float b = 1.0F;
  float a = 1.0F;
};

/// Colour of the index-th drone of the fleet (0-based): a fixed palette of saturated, well separated
/// hues (blue, purple, cyan, pink, yellow), cycling after the palette's end. None of them is the
/// target's or an obstacle's colour, so the render test can tell them apart from the pixels.
Rgba droneColour(std::size_t index);
/// Number of distinct colours before droneColour() cycles.
std::size_t droneColourCount();

/// Fixed colours of the other scene elements.
Rgba targetColour();      ///< green (as target_sim's drag handle)
Rgba obstacleColour();    ///< orange-red (as target_sim's drag handle)
Rgba attractiveColour();  ///< green-yellow
Rgba repulsiveColour();   ///< red
Rgba commandColour();     ///< white

/// Settings of the scene; defaults match the controller's and the paper's values.
struct VisualizationConfig {
  double hull_radius_m = 0.30;           ///< drone hull radius drawn as the body disc [m]
  double standoff_radius_m = 1.0;        ///< standoff circle radius around each target [m]
  /// Target sphere radius [m]; smaller than target_sim's drag handle (0.075 m) so the handle stays
  /// on top and can be grabbed with the mouse.
  double target_radius_m = 0.06;
  double heading_length_m = 0.7;         ///< heading arrow length [m]
  double vector_scale_s = 1.0;           ///< field vector length per speed [m per m/s]
  double min_vector_mps = 0.01;          ///< field vectors below this speed are not drawn [m/s]
  double trail_horizon_s = 20.0;         ///< how much history a trail shows [s]
  double trail_min_spacing_m = 0.02;     ///< trail points closer than this are skipped [m]
  std::size_t trail_max_points = 2000;   ///< hard bound on a trail's length
  double label_height_m = 0.18;          ///< text height of the labels [m]
  double publish_rate_hz = 10.0;         ///< marker update rate [Hz]
  int circle_segments = 64;              ///< segments of the standoff circle

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Closed horizontal circle (first point == last point) of `segments` segments around centre_W
/// at the centre's height. Throws std::invalid_argument if radius_m <= 0, segments < 3 or the centre
/// is not finite.
std::vector<Eigen::Vector3d> horizontalCircle_W(const Eigen::Vector3d& centre_W, double radius_m, int segments);

/// End point of an arrow drawing velocity v_W [m/s] from start_W, scale_s metres per m/s.
/// std::nullopt when the vector is shorter than min_mps or not finite (nothing worth drawing).
std::optional<Eigen::Vector3d> vectorArrowEnd_W(const Eigen::Vector3d& start_W, const Eigen::Vector3d& v_W,
                                                double scale_s, double min_mps);

/// End of the heading arrow: length_m along yaw_rad (rotation about z, from x) in the horizontal plane.
Eigen::Vector3d headingEnd_W(const Eigen::Vector3d& position_W, double yaw_rad, double length_m);

/// Yaw [rad] of a unit quaternion (w, x, y, z); throws std::invalid_argument if it is not finite or
/// far from unit norm.
double yawOf(double w, double x, double y, double z);

/// The label over a drone: "drone1\nTRACK  87 %" (battery "?" when negative/unknown) and, when the
/// link is not "OK", the link state on a third line.
std::string droneLabel(const std::string& name, const std::string& mode_name, double battery_percent,
                       const std::string& link_state);

/// Recent positions of one body: keeps points no older than horizon_s and at least min_spacing_m
/// apart; a stamp going backwards (simulation restart, bag loop) clears the trail.
class Trail {
 public:
  Trail(double horizon_s, double min_spacing_m, std::size_t max_points);
  /// Adds a sample; non-finite samples are ignored and counted.
  void add(double stamp_s, const Eigen::Vector3d& position_W);
  /// Oldest first.
  std::vector<Eigen::Vector3d> points() const;
  std::size_t size() const { return samples_.size(); }
  std::size_t rejected() const { return rejected_; }

 private:
  struct Sample {
    double stamp_s;
    Eigen::Vector3d position_W;
  };
  double horizon_s_;
  double min_spacing_m_;
  std::size_t max_points_;
  std::deque<Sample> samples_;
  std::size_t rejected_ = 0;
};

/// Drone names from a list of topic names: every "/<name>/<suffix>" (suffix e.g. "controller/state")
/// gives <name>, which may itself contain '/' (a nested namespace). Sorted, without duplicates.
std::vector<std::string> dronesFromTopics(const std::vector<std::string>& topics, const std::string& suffix);

}  // namespace pf_tracker::viz
