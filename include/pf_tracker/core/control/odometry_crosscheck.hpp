// Cross-check of the mocap own state against the drone's own odometry (the navdata's optical-flow
// velocity), to catch what a staleness test cannot: a mocap that is fresh but wrong.
//
// Over a sliding window (window_s) the mocap's horizontal displacement is compared with the integral of
// the navdata velocity (body frame, rotated into W with the mocap yaw of the moment). They disagree by
// more than tolerance_m + speed_fraction x |displacement| + timing_uncertainty_s x |velocity change|
// on confirm_samples own samples in a row ->
// the own state is declared wrong, latched until reset() (the controller resets it on the ground):
//  - a pose stuck while the drone moves (1 m/s: detected after ~0.3 s),
//  - a pose jump or two bodies' names swapped (the window spans the jump: detected at once),
//  - an axis flip or a Y-up frame, as soon as the drone moves along the affected axis.
// Not detectable: a constant offset that was already there before the window (nothing moves
// differently), a frozen pose while the drone stands still (BodyFilter's bitwise frozen test covers a
// frozen stream). The navdata velocity's own error (optical flow: roughly 10-20 % of the speed, worse
// below 0.3 m altitude) sets speed_fraction.
#pragma once

#include <Eigen/Core>

#include <deque>
#include <string>

namespace pf_tracker {

struct OdometryCrosscheckConfig {
  bool enabled = true;
  double window_s = 0.5;            ///< displacement window [s]
  double tolerance_m = 0.2;         ///< allowed disagreement over the window, plus the fraction below [m]
  double speed_fraction = 0.3;      ///< allowed relative error of the navdata velocity [-]
  /// The two clocks' uncertain offset (navdata stamped on arrival, mocap at capture, navdata held
  /// between packets): allowed extra = this x the change of the navdata velocity over the window [s].
  double timing_uncertainty_s = 0.15;
  int confirm_samples = 3;          ///< own samples in a row beyond the tolerance before it trips
  double navdata_max_gap_s = 0.25;  ///< a navdata gap longer than this in the window: no verdict [s]
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class OdometryCrosscheck {
 public:
  /// Throws std::invalid_argument when config is invalid.
  explicit OdometryCrosscheck(const OdometryCrosscheckConfig& config = OdometryCrosscheckConfig());

  /// The navdata velocity in the body frame (x forward, y left) [m/s] at stamp_s. Non-finite: ignored.
  void addNavdataVelocity(double stamp_s, const Eigen::Vector2d& velocity_B);
  /// The mocap own state at its sample stamp: horizontal position [m] and yaw [rad].
  /// Runs the check; returns false once the state is declared wrong.
  bool addOwnState(double stamp_s, const Eigen::Vector2d& position_W, double yaw_rad);

  /// True once the own state has been declared wrong (latched).
  bool tripped() const { return tripped_; }
  /// Why it tripped, with the figures ("" when not tripped).
  const std::string& reason() const { return reason_; }
  /// Largest disagreement seen since the last reset [m] (for the test report and diagnostics).
  double maxDisagreementM() const { return max_disagreement_m_; }
  /// Forgets the history and the verdict (on the ground, or when the check is re-armed).
  void reset();
  const OdometryCrosscheckConfig& config() const { return config_; }

 private:
  struct NavdataSample {
    double stamp_s;
    Eigen::Vector2d velocity_W;
  };
  struct OwnSample {
    double stamp_s;
    Eigen::Vector2d position_W;
  };
  /// Integral of the navdata velocity over [t0, t1] (zero-order hold); false when it has a gap.
  /// velocity_change_W: the navdata velocity at t1 minus the one at t0.
  bool integrate(double t0, double t1, Eigen::Vector2d* displacement_W, Eigen::Vector2d* velocity_change_W) const;

  OdometryCrosscheckConfig config_;
  std::deque<NavdataSample> navdata_;
  std::deque<OwnSample> own_;
  double last_yaw_rad_ = 0.0;
  bool have_yaw_ = false;
  int beyond_count_ = 0;
  bool tripped_ = false;
  std::string reason_;
  double max_disagreement_m_ = 0.0;
};

}  // namespace pf_tracker
