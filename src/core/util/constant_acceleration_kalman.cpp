#include "pf_tracker/core/util/constant_acceleration_kalman.hpp"

namespace pf_tracker {

Eigen::Matrix3d constantAccelerationTransition(double dt) {
  Eigen::Matrix3d F;
  F << 1.0, dt, 0.5 * dt * dt,  //
      0.0, 1.0, dt,             //
      0.0, 0.0, 1.0;
  return F;
}

void ConstantAccelerationAxis::predict(double dt, double jerk_psd) {
  const Eigen::Matrix3d F = constantAccelerationTransition(dt);
  const double dt2 = dt * dt, dt3 = dt2 * dt, dt4 = dt3 * dt, dt5 = dt4 * dt;
  Eigen::Matrix3d Q;
  Q << dt5 / 20.0, dt4 / 8.0, dt3 / 6.0,  //
      dt4 / 8.0, dt3 / 3.0, dt2 / 2.0,    //
      dt3 / 6.0, dt2 / 2.0, dt;
  x = F * x;
  P = F * P * F.transpose() + jerk_psd * Q;
}

double ConstantAccelerationAxis::correct(double innovation, double r) {
  const double S = P(0, 0) + r;
  const Eigen::Vector3d K = P.col(0) / S;
  x += K * innovation;
  P -= K * P.row(0);
  P = 0.5 * (P + P.transpose());
  return S;
}

}  // namespace pf_tracker
