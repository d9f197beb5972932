// One axis of a constant-acceleration Kalman filter (state: value, rate, acceleration; white-noise jerk
// of spectral density q; measurement: the value). The mocap's BodyFilter runs one per axis; the plant
// identifier runs the same on its command regressor, so that both sides of its regression pass through
// the filter the velocity it learns from came through. Pure C++ + Eigen.
#pragma once

#include <Eigen/Core>

namespace pf_tracker {

struct ConstantAccelerationAxis {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();      ///< value, rate, acceleration
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();  ///< covariance

  /// State transition over dt: x <- F x, P <- F P F' + q Q(dt).
  void predict(double dt, double jerk_psd);
  /// Fuses a measured value with variance r given its innovation (measured - predicted value);
  /// returns the innovation variance.
  double correct(double innovation, double r);
};

/// The constant-acceleration transition matrix over dt.
Eigen::Matrix3d constantAccelerationTransition(double dt);

}  // namespace pf_tracker
