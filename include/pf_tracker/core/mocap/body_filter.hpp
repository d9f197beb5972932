// State estimate of one motion-capture body from stamped poses: position, velocity, yaw and yaw rate
// in the world frame W, with duplicate/out-of-order stamps ignored, a jump gate and a staleness test.
//
// Model: each of x, y, z and yaw is an independent constant-acceleration Kalman filter (state: value,
// rate, acceleration; white-noise jerk of spectral density q). A constant-velocity model cannot meet
// 3 cm/s on a 1 m/s, 1 m radius circle at 120 Hz with 1 mm noise (its velocity lags the centripetal
// acceleration by sqrt(2)/bandwidth, and a bandwidth high enough for 20 ms lag lets through ~6 cm/s of
// noise); the constant-acceleration model tracks it with zero lag and ~2 cm/s noise (see
// doc/readme/mocap.md). The filter runs at each sample's own stamp, so any rate and jitter work.
#pragma once

#include "pf_tracker/core/util/constant_acceleration_kalman.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <string>

namespace pf_tracker {

/// Tuning of BodyFilter. Defaults suit a 100-360 Hz optical mocap with ~1 mm noise.
struct BodyFilterConfig {
  double position_noise_m = 1e-3;            ///< measurement noise std per axis [m]
  double yaw_noise_rad = 2e-3;               ///< yaw measurement noise std [rad]
  double jerk_psd = 2.0;                     ///< white-noise jerk spectral density, position [m^2/s^5]
  double yaw_jerk_psd = 30.0;                ///< same for yaw [rad^2/s^5]
  double init_velocity_std_mps = 2.0;        ///< prior velocity std at (re)initialisation [m/s]
  double init_acceleration_std_mps2 = 5.0;   ///< prior acceleration std at (re)initialisation [m/s^2]
  double init_yaw_rate_std_radps = 2.0;      ///< prior yaw-rate std [rad/s]
  double jump_gate_m = 0.2;                  ///< reject a sample farther than this from the prediction [m]
  double yaw_gate_rad = 0.5;                 ///< reject a sample whose yaw differs more than this [rad]
  int jump_reset_count = 10;                 ///< after this many consecutive rejected jumps, restart there
  /// A pose repeated bit for bit this many times in a row with advancing stamps is a frozen stream
  /// (PX4's "stuck"): a real optical mocap always carries sub-millimetre noise, so from this sample on
  /// the repeats are rejected and the body goes stale. 0 disables the check.
  int frozen_after_identical = 10;
  double stale_after_s = 0.15;               ///< stale when the newest accepted stamp is older [s]
  int min_samples = 10;                      ///< accepted samples after (re)initialisation before valid
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// What update() did with a sample.
enum class SampleStatus : std::uint8_t {
  kInitialized,  ///< first sample, or first after a gap longer than stale_after_s, or after a teleport
  kAccepted,     ///< fused
  kDuplicate,    ///< stamp equal to the newest one: ignored
  kOutOfOrder,   ///< stamp older than the newest one: ignored
  kJump,         ///< beyond the jump gate: rejected (does not refresh the stale timer)
  kInvalid,      ///< NaN/Inf, or a quaternion far from unit norm: rejected
  kFrozen,       ///< the same pose bit for bit frozen_after_identical times: rejected (goes stale)
};
const char* toString(SampleStatus s);

/// Filtered state in the world frame at stamp_s. Twist is expressed in W (not in the body frame).
struct BodyEstimate {
  double stamp_s = 0.0;                               ///< stamp of the newest accepted sample [s]
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();     ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();     ///< [m/s]
  Eigen::Vector3d acceleration_W = Eigen::Vector3d::Zero(); ///< [m/s^2]
  double yaw_rad = 0.0;                               ///< filtered yaw about W z, in (-pi, pi]
  double yaw_rate_radps = 0.0;                        ///< [rad/s] about W z
  /// Orientation: filtered yaw composed with the newest measured roll and pitch.
  Eigen::Quaterniond orientation_W = Eigen::Quaterniond::Identity();
  Eigen::Vector3d position_var_m2 = Eigen::Vector3d::Zero();   ///< diagonal covariance [m^2]
  Eigen::Vector3d velocity_var_m2ps2 = Eigen::Vector3d::Zero();///< diagonal covariance [m^2/s^2]
  double yaw_var_rad2 = 0.0;
  double yaw_rate_var_rad2ps2 = 0.0;
};

/// Kalman filter for one body. Not thread-safe; one instance per body.
class BodyFilter {
 public:
  /// Throws std::invalid_argument if config is invalid.
  explicit BodyFilter(const BodyFilterConfig& config = BodyFilterConfig());

  /// Fuses the pose measured at stamp_s [s]. Never throws for bad data: returns kInvalid instead.
  SampleStatus update(double stamp_s, const Eigen::Vector3d& position_W,
                      const Eigen::Quaterniond& orientation_W);

  /// True once a sample has been accepted.
  bool initialized() const { return initialized_; }
  /// True when initialized, not stale at now_s, and at least min_samples fused since (re)init.
  bool valid(double now_s) const { return !stale(now_s) && samples_since_init_ >= config_.min_samples; }
  /// True when never initialized or the newest accepted stamp is older than stale_after_s at now_s.
  bool stale(double now_s) const;
  /// now_s - newest accepted stamp [s]; +inf before the first sample.
  double age(double now_s) const;
  /// Estimate at the newest accepted stamp (no extrapolation).
  const BodyEstimate& estimate() const { return estimate_; }
  /// Estimate predicted forward to t_s >= stamp (constant acceleration), for consumers that need
  /// a pose at another time. Does not change the filter.
  BodyEstimate predict(double t_s) const;
  int samplesSinceInit() const { return samples_since_init_; }
  const BodyFilterConfig& config() const { return config_; }
  /// Forget everything (next sample initializes).
  void reset();

 private:
  void initialize(double stamp_s, const Eigen::Vector3d& p, double yaw);
  void publishEstimate(double stamp_s);

  BodyFilterConfig config_;
  bool initialized_ = false;
  int samples_since_init_ = 0;
  int consecutive_jumps_ = 0;
  double last_stamp_s_ = 0.0;       // newest stamp seen (accepted or jump), for duplicate detection
  double last_accepted_s_ = 0.0;    // newest accepted stamp, for staleness
  ConstantAccelerationAxis axes_[3];  // x, y, z
  ConstantAccelerationAxis yaw_;
  Eigen::Quaterniond tilt_ = Eigen::Quaterniond::Identity();  // roll/pitch part of the newest sample
  Eigen::Matrix<double, 7, 1> last_raw_pose_ = Eigen::Matrix<double, 7, 1>::Zero();  // p, q as received
  int identical_repeats_ = 0;       // consecutive samples equal to last_raw_pose_ (0 = the first)
  BodyEstimate estimate_;
};

/// Sample rate over a sliding window of stamps.
class RateEstimator {
 public:
  explicit RateEstimator(std::size_t window = 64) : window_(window) {}
  void add(double stamp_s);
  /// Samples per second over the window; 0 with fewer than two samples.
  double rateHz() const;
  void clear() { stamps_.clear(); }

 private:
  std::size_t window_;
  std::deque<double> stamps_;
};

/// Per-status counters for diagnostics.
struct SampleCounters {
  std::uint64_t initialized = 0, accepted = 0, duplicate = 0, out_of_order = 0, jump = 0, invalid = 0,
                frozen = 0;
  void count(SampleStatus s);
};

/// Yaw about W z of an orientation (ZYX convention).
double yawOf(const Eigen::Quaterniond& q_W);

}  // namespace pf_tracker
