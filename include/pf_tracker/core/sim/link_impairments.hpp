// What the Wi-Fi link between a real AR.Drone and its ground station adds to the emulated drone:
// command latency with jitter, per-packet loss of AT commands and of navdata, and noise on the
// navdata the drone reports. Seeded, so a run is reproducible. Pure C++, no I/O, no clock; used by
// the emulator (ardrone_emulator_core) and by the core closed loop (closed_loop_sim).
#pragma once

#include <cstdint>
#include <random>
#include <string>

namespace pf_tracker {

enum class JitterDistribution {
  kUniform,      ///< latency + U(-jitter, +jitter)
  kNormal,       ///< latency + N(0, jitter^2)
  kExponential,  ///< latency + Exp(mean jitter): Wi-Fi retries, a one-sided tail
};
/// "uniform" | "normal" | "exponential"; throws std::invalid_argument naming the field otherwise.
JitterDistribution parseJitterDistribution(const std::string& text, const std::string& field);
const char* toString(JitterDistribution d);

struct LinkImpairmentConfig {
  double latency_jitter_s = 0.0;                      ///< spread of the command latency [s] (0 = none)
  JitterDistribution jitter_distribution = JitterDistribution::kUniform;
  double at_loss_rate = 0.0;                          ///< fraction of AT datagrams lost, [0, 1)
  double navdata_loss_rate = 0.0;                     ///< fraction of navdata packets lost, [0, 1)
  double navdata_velocity_noise_mps = 0.0;            ///< std dev on navdata vx, vy, vz [m/s]
  double navdata_altitude_noise_m = 0.0;              ///< std dev on the navdata altitude [m]
  double navdata_attitude_noise_rad = 0.0;            ///< std dev on navdata roll, pitch, yaw [rad]
  std::uint32_t seed = 1;
  bool any() const;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The random draws of one link (one drone). Not thread-safe: the owner serialises calls.
class LinkImpairments {
 public:
  explicit LinkImpairments(const LinkImpairmentConfig& config);
  /// Delay of the next command: base_latency_s plus a jitter draw, never negative [s].
  double commandDelay(double base_latency_s);
  bool dropAt();
  bool dropNavdata();
  /// Zero-mean Gaussian draws with the configured standard deviations.
  double velocityNoise();
  double altitudeNoise();
  double attitudeNoise();
  const LinkImpairmentConfig& config() const { return config_; }

 private:
  double gaussian(double sigma);
  LinkImpairmentConfig config_;
  std::mt19937 rng_;
};

}  // namespace pf_tracker
