// Online identification of the horizontal AR.Drone model from what the controller already has: the
// tilt it commanded and the mocap velocity that followed (SAFETY.md section 5). Pure C++ + Eigen.
//
// Model, per horizontal world axis, with f_B the commanded horizontal unit-thrust component in the
// body frame (what the firmware flies relative to its own heading) passed through the airframe's
// first-order tilt lag (in the body frame, where the attitude loop runs) after the command latency D,
// and turned into the world frame with the heading the drone has while it flies it:
//     dv/dt = theta1 R(yaw(t)) f_B,lag(t - D) - theta2 v + R(yaw(t)) b_B,   theta1 = c1 c2,  theta2 = c1
// with b_B a constant acceleration in the body frame (a flat trim tilts the thrust in the body frame,
// so in the world frame it turns with the drone). Both rotations use the measured heading: a
// world-frame bias, or a tilt lagged in the world frame at the heading the mapper predicted, cannot fit
// a drone that yaws, and the drag absorbed the difference (10-40 % in make sweep's runs, measured).
// One recursive-least-squares estimator per candidate delay and tilt lag (a bank), compared on their
// a-priori residuals and averaged with likelihood weights (the delay comes out between candidates); the regressors are window means matched to the velocity increment over the
// window (the velocity's and the heading's means integrated over every sample of the window, not the
// mean of its two ends).
// Excitation gate: an estimator forgets (and so can move) only while the windowed information matrix
// has enough excitation in every direction; while hovering nothing changes (no covariance windup).
// Bounds: an estimate outside [bound_low, bound_high] x nominal is not used (nominal is kept).
#pragma once

#include "pf_tracker/core/util/constant_acceleration_kalman.hpp"

#include <Eigen/Core>

#include <deque>
#include <vector>

namespace pf_tracker {

struct PlantIdentifierConfig {
  double nominal_drag_per_s = 0.58;       ///< c1 the mapping starts from [1/s]
  double nominal_thrust_speed_mps = 17.8; ///< c2 [m/s]
  std::vector<double> delays_s = {0.05, 0.10, 0.15, 0.20, 0.25, 0.30};  ///< candidate D [s]
  /// First-order lag of the tilt behind the command [s], >= 0 (0: none). A lag modelled as a delay
  /// biases the drag estimate by ~25 % (measured), so it is modelled.
  double tilt_time_constant_s = 0.1;
  /// Candidate tilt lags [s], each >= 0: the bank then spans delays x lags and the estimate says which
  /// fits (an airframe whose attitude loop is slower than modelled). Empty: tilt_time_constant_s only.
  std::vector<double> tilt_candidates_s;
  double window_s = 0.1;                  ///< velocity increment window [s], > 0
  double forgetting = 0.995;              ///< per window while excited, (0, 1]
  double info_window_s = 3.0;             ///< the excitation test looks this far back [s]
  /// Smallest eigenvalue of the (normalised) windowed information matrix to count as excited [-].
  double min_excitation = 0.02;
  double bound_low = 0.5, bound_high = 2.0;  ///< accepted range, as factors of nominal
  /// Confidence stays 0 until this many excited windows have been used [-].
  int min_updates = 20;
  /// The velocities given to addVelocity come out of a constant-acceleration Kalman filter (the mocap's
  /// BodyFilter) with this white-jerk spectral density [m^2/s^5] on positions of velocity_filter_noise_m
  /// noise: the command regressor is then passed through the same filter, at the velocity samples'
  /// stamps, so that both sides of the regression have been through it (the filter is linear: the
  /// model holds exactly for the filtered signals). 0: the velocity is taken as it is. The filter's
  /// ~2-4 Hz bandwidth amplifies the velocity's response to a tilt change by up to 1.4x at 2 Hz, which
  /// the model would otherwise read as drag (doc/readme/ident.md).
  double velocity_filter_jerk_psd = 0.0;
  double velocity_filter_noise_m = 1e-3;              ///< [m], > 0
  double velocity_filter_init_velocity_std_mps = 2.0;      ///< the filter's prior at start [m/s]
  double velocity_filter_init_acceleration_std_mps2 = 5.0; ///< [m/s^2]
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

struct PlantEstimate {
  double drag_per_s = 0.58;        ///< c1 [1/s]
  double thrust_speed_mps = 17.8;  ///< c2 [m/s]
  double delay_s = 0.1;            ///< best effective delay D [s]
  double tilt_time_constant_s = 0.1;  ///< best tilt lag among the candidates [s]
  /// Constant acceleration (flat trim) in the body frame [m/s^2].
  Eigen::Vector2d bias_mps2_B = Eigen::Vector2d::Zero();
  /// The same in the world frame at the last heading seen [m/s^2].
  Eigen::Vector2d bias_mps2_W = Eigen::Vector2d::Zero();
  double excitation = 0.0;         ///< smallest eigenvalue of the windowed information [-]
  double residual_rms_mps2 = 0.0;  ///< a-priori residual of the chosen delay [m/s^2]
  std::size_t updates = 0;         ///< windows used
  bool valid = false;              ///< excited enough once, and inside the bounds: use it
  /// Relative standard deviation of c1 and of c2 (the larger), from the chosen estimator's covariance
  /// scaled by its residual variance [-]; 1 until the first update.
  double relative_sd = 1.0;
  /// 1 - relative_sd / 0.2, clamped to [0, 1]: 0 at 20 % uncertainty or worse, 0.5 at 10 %, 1 when exact [-].
  double confidence = 0.0;
};

class PlantIdentifier {
 public:
  /// Throws std::invalid_argument (config.validate()).
  explicit PlantIdentifier(const PlantIdentifierConfig& config = PlantIdentifierConfig());

  /// The horizontal unit-thrust component commanded at stamp_s, body frame (commandedThrustTilt_B; held
  /// until the next). Stamps must not go backwards (std::invalid_argument); non-finite values are rejected.
  void addCommand(double stamp_s, const Eigen::Vector2d& thrust_tilt_B);
  /// A measured velocity (mocap) and the heading at stamp_s, world frame; closes a window every window_s.
  /// The heading turns the body-frame tilt and bias into the world frame.
  void addVelocity(double stamp_s, const Eigen::Vector2d& velocity_W, double yaw_rad = 0.0);
  /// Forget the data (not the estimate): e.g. after a hover or a mode change broke the command stream.
  void resetData();

  const PlantEstimate& estimate() const { return estimate_; }
  /// One candidate of the bank as it stands (for diagnostics and tests).
  struct CandidateView {
    double delay_s, tilt_time_constant_s, drag_per_s, thrust_speed_mps, residual_rms_mps2;
    double weight;  ///< its share of the estimate (likelihood weights, summing to 1; 0 before any update)
  };
  std::vector<CandidateView> candidates() const;
  const PlantIdentifierConfig& config() const { return config_; }

 private:
  struct Candidate {
    double delay_s;
    std::size_t lag;            // index into lags_
    Eigen::Vector4d theta;      // theta1, theta2, b_B x, b_B y
    Eigen::Matrix4d P;
    double cost = 0.0;          // weighted least-squares cost of the current fit [m^2/s^4]
    double count = 0.0;         // weighted number of equations in it
    double weight = 0.0;        // share of the estimate, set by choose()
  };
  // One window [t0, t1]: velocity increment v1 - v0, the window means of v and of (cos, sin) yaw.
  struct Window {
    double t0, t1;
    Eigen::Vector2d v0, v1, v_mean, heading_mean;  // heading_mean = (mean cos yaw, mean sin yaw)
    const std::vector<std::pair<double, double>>* yaw;  // (stamp, unwrapped yaw) over [t0, t1], oldest first
  };
  // Window mean of R(yaw(t)) f_B,lag(t - delay) over [w.t0, w.t1], world frame (through the
  // velocity's filter when velocity_filter_jerk_psd > 0).
  Eigen::Vector2d meanCommand_W(std::size_t lag, double delay_s, const Window& w) const;
  // The command regressor through the velocity's filter, per tilt-lag candidate: the world-frame
  // integral of the lagged command is the filter's "position", its rate the filtered command.
  struct CommandFilter {
    ConstantAccelerationAxis axis[2];
    Eigen::Vector2d integral_W = Eigen::Vector2d::Zero();
    double integrated_to_s = 0.0;
    double last_sample_s = 0.0;
    bool started = false;
    std::deque<std::pair<double, Eigen::Vector2d>> out;  // (velocity sample stamp, filtered command, world)
  };
  void filterCommands(double stamp_s, double yaw_rad);
  bool filteringCommands() const { return config_.velocity_filter_jerk_psd > 0.0; }
  void extendLag(double until_s);
  Eigen::Vector2d commandAt(double t_s) const;
  void update(const Window& w);
  void choose();
  static double residualRms(const Candidate& c);

  PlantIdentifierConfig config_;
  std::deque<std::pair<double, Eigen::Vector2d>> commands_;  // (stamp, f_B), oldest first
  std::vector<double> lags_;                                  // candidate tilt lags [s]
  std::vector<std::deque<std::pair<double, Eigen::Vector2d>>> lagged_;  // per lag: f_B lagged, 5 ms grid
  std::vector<Candidate> bank_;
  std::vector<CommandFilter> command_filters_;                // per lag, when filteringCommands()
  std::deque<std::pair<double, Eigen::Matrix4d>> info_;      // per-window phi phi^T, for the gate
  bool have_window_start_ = false;
  double window_start_s_ = 0.0;
  Eigen::Vector2d window_start_v_ = Eigen::Vector2d::Zero();
  // Running integrals over the open window (trapezoid over every sample) and the last sample.
  Eigen::Vector2d window_v_integral_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d window_heading_integral_ = Eigen::Vector2d::Zero();
  double last_sample_s_ = 0.0;
  Eigen::Vector2d last_sample_v_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d last_sample_heading_ = Eigen::Vector2d(1.0, 0.0);
  std::vector<std::pair<double, double>> window_yaw_;  // the open window's (stamp, unwrapped yaw)
  // The heading rate between the last two velocity samples, for filterCommands [rad/s].
  double filter_yaw_rate_radps_ = 0.0;
  double filter_last_yaw_s_ = 0.0, filter_last_yaw_rad_ = 0.0;
  bool filter_has_yaw_ = false;
  double last_command_s_ = -1e300, last_velocity_s_ = -1e300;
  bool excited_once_ = false;
  PlantEstimate estimate_;
};

/// The horizontal unit-thrust component the firmware flies for cmd_vel fractions (ardrone_autonomy
/// semantics: linear_x forward -> pitch = linear_x e_max nose down, linear_y left -> roll), body frame:
/// f_B = (cos(roll) sin(pitch), -sin(roll)).
Eigen::Vector2d commandedThrustTilt_B(double linear_x, double linear_y, double euler_angle_max_rad);
/// The same at heading yaw, world frame (f_B rotated by yaw).
Eigen::Vector2d commandedThrustTilt_W(double linear_x, double linear_y, double yaw_rad, double euler_angle_max_rad);

}  // namespace pf_tracker
