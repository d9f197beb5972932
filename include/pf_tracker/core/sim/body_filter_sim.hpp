// The simulated motion-capture camera system (used by mocap_sim, and by the body-filter tests):
// interpolates each body's ground truth to the capture time, adds Gaussian noise, and hides bodies
// during occlusion episodes (random, seeded, and/or scripted). Latency is applied by the caller: a
// frame captured at t is published at t + latency with stamp t, as a real mocap driver does.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace pf_tracker {

/// One scripted occlusion: the body is invisible for t in [start_s, start_s + duration_s).
struct OcclusionEpisode {
  std::string body;
  double start_s = 0.0;     ///< since the start of the simulation [s]
  double duration_s = 0.0;  ///< [s]
};

struct MocapSimConfig {
  double rate_hz = 120.0;                        ///< frame rate [Hz]
  double latency_s = 0.005;                      ///< capture -> publication [s]
  double position_noise_m = 1e-3;                ///< Gaussian std per axis [m]
  double orientation_noise_rad = 0.1 * M_PI / 180.0;  ///< Gaussian std per rotation axis [rad]
  double occlusion_rate_hz = 0.0;                ///< random episodes per second per body [1/s]
  double occlusion_min_s = 0.1, occlusion_max_s = 0.5;  ///< random episode duration range [s]
  std::vector<OcclusionEpisode> scripted;        ///< deterministic episodes (tests, demos)
  std::uint32_t seed = 1;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Truth samples of one body, interpolated to any time (linear position, slerp orientation); beyond the
/// newest sample it extrapolates with the newest velocity for at most max_extrapolation_s.
class PoseHistory {
 public:
  explicit PoseHistory(double keep_s = 1.0, double max_extrapolation_s = 0.1)
      : keep_s_(keep_s), max_extrapolation_s_(max_extrapolation_s) {}
  /// Appends a truth sample; a stamp not newer than the newest one replaces nothing and is ignored.
  /// Returns false for non-finite input or an old stamp.
  bool add(double t_s, const Eigen::Vector3d& p_W, const Eigen::Quaterniond& q_W, const Eigen::Vector3d& v_W);
  /// Pose at t_s; nullopt when empty, before the oldest kept sample, or too far past the newest.
  std::optional<std::pair<Eigen::Vector3d, Eigen::Quaterniond>> at(double t_s) const;
  bool empty() const { return samples_.empty(); }
  void clear() { samples_.clear(); }

 private:
  struct Sample {
    double t;
    Eigen::Vector3d p, v;
    Eigen::Quaterniond q;
  };
  double keep_s_, max_extrapolation_s_;
  std::deque<Sample> samples_;
};

class MocapObserver {
 public:
  /// Throws std::invalid_argument for an invalid config or a scripted episode naming an unknown body.
  MocapObserver(const MocapSimConfig& config, const std::vector<std::string>& bodies);
  /// Measurement of body index `body` captured at t_s (seconds since the simulation start, non-decreasing
  /// per body): nullopt while occluded, otherwise the truth plus noise.
  std::optional<std::pair<Eigen::Vector3d, Eigen::Quaterniond>> observe(std::size_t body, double t_s,
                                                                         const Eigen::Vector3d& p_W,
                                                                         const Eigen::Quaterniond& q_W);
  /// True if body is occluded at t_s (advances that body's random episode stream to t_s).
  bool occluded(std::size_t body, double t_s);
  const MocapSimConfig& config() const { return config_; }

 private:
  struct BodyNoise {
    std::mt19937 rng;
    double next_start = 0.0, next_end = 0.0;  // next random episode
  };
  void drawEpisode(BodyNoise& b, double from_s);

  MocapSimConfig config_;
  std::vector<std::string> names_;
  std::vector<BodyNoise> noise_;
};

}  // namespace pf_tracker
