// A short identification flight before TRACK (issue 12): a reference that sweeps back and forth
// through the hover point at constant speed, first along world x, then along y, so that the identifier (PlantIdentifier) sees acceleration and drag in both
// horizontal axes before the first approach, which otherwise has to be flown on the nominal constants
// (the estimate needs ~4 s of excited flight; experiment 1 brakes 1.5 s after TRACK). Pure C++.
#pragma once

#include "pf_tracker/core/ident/plant_identifier.hpp"

#include <Eigen/Core>

namespace pf_tracker {

struct IdentificationManeuverConfig {
  /// Largest distance of the reference from the hold point [m], (0, 2]: a triangle wave of this
  /// amplitude, so the drone stays inside a square of twice it around the hold point (2 m x 2 m by
  /// default; a smaller room sets 0.5 m with a 2 s period, at the cost below).
  double amplitude_m = 1.0;
  /// Period of the triangle wave [s], > 0. Speed 4 amplitude / period (1 m/s by default: the drag is
  /// seen well above the mocap velocity noise); the reversals are where tilt and velocity decorrelate.
  /// 4 s rather than 2 s: the drag (c1 ~0.6 /s) shows in the legs flown at constant speed, which a
  /// 2 s period hardly has once latency and tilt lag are taken off; at 2 s the split between c1 and
  /// c2 followed the delay estimate. make sweep's goal-domain runs, 3 seed sets of 216 (session 9):
  /// experiment 1 met 209 / 211 / 211 -> 215 / 213 / 212, c1 and c2 within 10 % 204 / 209 / 202 ->
  /// 214 / 214 / 215, flights confident 215 / 216 -> 216 / 216, mean flight 5.7 -> 4.5 s (max 19 -> 7.8 s).
  double period_s = 4.0;
  /// Periods flown along x, then as many along y; the pattern repeats until the estimate is confident
  /// or max_duration_s has passed [-], >= 1.
  int periods_per_axis = 2;
  /// [s], >= period_s. 20: on a weak airframe at 0.1-0.2 s latency the estimate is often not yet
  /// confident at 12 s, and only a confident flight raises the tilt limit (auto_tilt_limit): with 12 s,
  /// experiment 3 met its goal in 208 of 216 goal-domain sweep runs, with 20 s in 214.
  double max_duration_s = 20.0;
  /// Done once the estimate is valid with at least this confidence (PlantEstimate::confidence) [0, 1];
  /// the hold point is then the one asked for again (the drone flies back to it).
  double min_confidence = 0.5;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The hold-point offsets of the manoeuvre, as a function of the time since it started.
class IdentificationManeuver {
 public:
  /// Throws std::invalid_argument (config.validate()).
  explicit IdentificationManeuver(const IdentificationManeuverConfig& config = IdentificationManeuverConfig());

  /// Starts (or restarts) at elapsed time 0.
  void start(double now_s);
  /// The reference at now_s, relative to the hold point: offset [m] and velocity [m/s] (z = 0); zero
  /// once done() or before start().
  struct Reference {
    Eigen::Vector3d offset_W = Eigen::Vector3d::Zero();
    Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();
  };
  Reference reference(double now_s) const;
  /// Updates the completion from the latest estimate; true once the manoeuvre is over (confident at the
  /// or max_duration_s reached). A finished manoeuvre stays finished until start().
  bool update(double now_s, const PlantEstimate& estimate);
  /// Ends it now (an operator's request): not identified.
  void abort() { if (running()) done_ = true; }
  bool running() const { return started_ && !done_; }
  bool done() const { return done_; }
  /// Whether the estimate was confident when it ended (false: it gave up at max_duration_s).
  bool identified() const { return identified_; }
  const IdentificationManeuverConfig& config() const { return config_; }

 private:
  IdentificationManeuverConfig config_;
  bool started_ = false;
  bool done_ = false;
  bool identified_ = false;
  double start_s_ = 0.0;
};

}  // namespace pf_tracker
