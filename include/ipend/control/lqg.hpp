// SPDX-License-Identifier: MIT
#pragma once

/// LQG for the discrete model about (z*, u*): z_{k+1} − z* = A (z_k − z*) + B (u_k − u*) + w_k,
/// y_k = C z_k + v_k. The composition of the two steady-state designs (separation principle):
/// the regulator u_k = u* − K (ẑ_k − z*) of dlqr(A, B, Qx, Ru) on the estimate ẑ_k of the
/// steady-state Kalman filter of dlqe(A, C, Qw, Rv) (estimation/kalman_filter.hpp); the loop's
/// eigenvalues are those of A − B K and of A − A M C.

#include <utility>

#include <Eigen/Core>

#include "ipend/control/kalman.hpp"
#include "ipend/control/linearize.hpp"
#include "ipend/control/lqr.hpp"
#include "ipend/estimation/kalman_filter.hpp"

namespace ipend {

/// The steady-state filter of the design `k` (dlqe of A, C, Q, R): the fixed gain M = k.gain,
/// started at ẑ_0⁻ = `start` with P_0⁻ = k.P (its steady state).
inline KalmanFilter steady_state_filter(const DiscreteSystem<double>& sys, const Eigen::MatrixXd& C,
                                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                        const Kalman<double>& k, const Eigen::VectorXd& z_op,
                                        double u_op, const Eigen::VectorXd& start) {
  KalmanFilter f(sys.A, sys.B, C, Q, R, z_op, u_op);
  f.fix_gain(k.gain);
  f.reset(start, k.P);
  return f;
}

/// An LQG controller: the regulator's gain and the filter, with both designs.
struct Lqg {
  Lqr<double> regulator;
  Kalman<double> estimator_design;
  KalmanFilter filter;
  Eigen::VectorXd z_op;
  double u_op = 0.0;

  /// u_k = u* − K (ẑ_k − z*) of the estimate after the measurement y_k. The caller then calls
  /// filter.predict with the input the plant gets (u_k, or its saturated or delayed value).
  double control(const Eigen::VectorXd& y) {
    const Eigen::VectorXd& z_hat = filter.update(y);
    return u_op - (regulator.K * (z_hat - z_op))(0);
  }
};

/// The LQG design of the header. Throws InvalidArgument as dlqr and dlqe do (naming their
/// argument), the filter's checks as KalmanFilter's; the filter starts at z_op.
inline Lqg lqg(const DiscreteSystem<double>& sys, const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qx,
               const Eigen::MatrixXd& Ru, const Eigen::MatrixXd& Qw, const Eigen::MatrixXd& Rv,
               const Eigen::VectorXd& z_op, double u_op) {
  Lqr<double> regulator = dlqr(sys.A, sys.B, Qx, Ru);
  Kalman<double> design = dlqe(sys.A, C, Qw, Rv);
  KalmanFilter filter = steady_state_filter(sys, C, Qw, Rv, design, z_op, u_op, z_op);
  return Lqg{std::move(regulator), std::move(design), std::move(filter), z_op, u_op};
}

}  // namespace ipend
