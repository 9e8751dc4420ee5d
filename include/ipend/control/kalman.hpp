// SPDX-License-Identifier: MIT
#pragma once

/// Steady-state Kalman gains (`ipend kalman`, docs/CONTROL.md) for ẋ = A x + w, y = C x + v (or
/// x_{k+1} = A x_k + w_k, y_k = C x_k + v_k), with white noises of covariances Q (every state:
/// G = I) and R. The duals of the LQR's Riccati equations (lqr.hpp):
///   continuous (as Octave's lqe):  A P + P Aᵀ − P Cᵀ R⁻¹ C P + Q = 0,  L = P Cᵀ R⁻¹,
///     estimator x̂' = A x̂ + B u + L (y − C x̂), error dynamics A − L C;
///   discrete (as Octave's dlqe):   P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q (P the predicted
///     covariance), the measurement-update gain M = P Cᵀ (C P Cᵀ + R)⁻¹, the updated covariance
///     Z = P − M C P, x̂_k = x̂_k⁻ + M (y_k − C x̂_k⁻), x̂_{k+1}⁻ = A x̂_k + B u_k, error dynamics
///     A − A M C.

#include <cmath>
#include <complex>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SVD>

#include "ipend/control/lqr.hpp"
#include "ipend/core/check.hpp"

namespace ipend {

/// A steady-state Kalman design: the gain (L continuous, M discrete; n × m), the covariance P
/// (continuous: of the estimation error; discrete: predicted, before the measurement update), Z
/// (discrete: after the update; continuous: P), the estimator's error-dynamics eigenvalues as
/// poles() sorts them and the relative residual of P's Riccati equation (care_residual or
/// dare_residual of the dual pair).
template <typename Scalar = double>
struct Kalman {
  MatrixX<Scalar> gain, P, Z;
  VectorXc<Scalar> estimator_eigenvalues;
  Scalar residual{0};
};

namespace detail {

/// Refuses an undetectable (A, C): a mode λ of A that is not asymptotically stable (Re λ ≥ 0, or
/// |λ| ≥ 1 discrete) with σ_min([A − λI; C]) ≤ 1e-9 · max(‖A‖, ‖C‖): no estimator converges on it.
template <typename Scalar>
void require_detectable(const MatrixX<Scalar>& A, const MatrixX<Scalar>& C, bool discrete) {
  using Cx = std::complex<Scalar>;
  const Eigen::Index n = A.rows(), m = C.rows();
  const VectorXc<Scalar> l = poles(A);
  const Scalar tol = Scalar(1e-9) * std::max(Scalar(A.norm()), Scalar(C.norm()));
  MatrixXc<Scalar> P(n + m, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool stable = discrete ? std::abs(l(i)) < Scalar(1) : l(i).real() < Scalar(0);
    if (stable) continue;
    P.topRows(n) = A.template cast<Cx>();
    P.topRows(n).diagonal().array() -= l(i);
    P.bottomRows(m) = C.template cast<Cx>();
    if (Eigen::JacobiSVD<MatrixXc<Scalar>>(P).singularValues()(n - 1) <= tol)
      fail("C", "the measured outputs do not see the mode " + format_number(l(i).real()) +
                    (l(i).imag() >= 0 ? "+" : "") + format_number(l(i).imag()) +
                    "i, which is not stable: (A, C) is not detectable, no estimator converges");
  }
}

template <typename Scalar>
void check_kalman_inputs(const MatrixX<Scalar>& A, const MatrixX<Scalar>& C,
                         const MatrixX<Scalar>& Q, const MatrixX<Scalar>& R) {
  require_square("A", A);
  const Eigen::Index n = A.rows();
  if (C.cols() != n || C.rows() == 0)
    fail("C", "expected m x " + std::to_string(n) + " with m >= 1, got " +
                  shape(C.rows(), C.cols()));
  require_matrix("C", C, C.rows(), n);
  require_matrix("Q", Q, n, n);
  require_matrix("R", R, C.rows(), C.rows());
  require_symmetric("Q", Q, false);
  require_symmetric("R", R, true);
}

}  // namespace detail

/// The continuous steady-state Kalman–Bucy filter (lqe): P from the CARE of the dual pair
/// (Aᵀ, Cᵀ), L = P Cᵀ R⁻¹, eigenvalues of A − L C. Q symmetric ≥ 0 (n × n), R symmetric > 0
/// (m × m). Throws InvalidArgument naming the argument on bad input, an undetectable (A, C)
/// ("C"), and when no stabilizing solution exists ("Q": a mode on the imaginary axis that the
/// process noise does not reach).
template <typename Scalar>
Kalman<Scalar> lqe(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& C, const MatrixArg<Scalar>& Q,
                   const MatrixArg<Scalar>& R) {
  detail::check_kalman_inputs<Scalar>(A, C, Q, R);
  detail::require_detectable<Scalar>(A, C, false);
  Kalman<Scalar> k;
  const MatrixX<Scalar> At = A.transpose(), Ct = C.transpose();
  try {
    k.P = care(At, Ct, Q, R);
  } catch (const InvalidArgument& e) {
    detail::fail("Q", std::string("no stabilizing filter: ") + e.what());
  }
  const MatrixX<Scalar> Rs = Scalar(0.5) * (R + R.transpose());
  k.gain = MatrixX<Scalar>(Rs.llt().solve(C * k.P)).transpose();
  k.Z = k.P;
  k.estimator_eigenvalues = poles(MatrixX<Scalar>(A - k.gain * C));
  k.residual = care_residual(At, Ct, MatrixX<Scalar>(Scalar(0.5) * (Q + Q.transpose())), Rs, k.P);
  return k;
}

/// The discrete steady-state Kalman filter (dlqe): P (predicted) from the DARE of the dual pair,
/// M = P Cᵀ (C P Cᵀ + R)⁻¹, Z = P − M C P, eigenvalues of A − A M C. Throws as lqe.
template <typename Scalar>
Kalman<Scalar> dlqe(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& C,
                    const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R) {
  detail::check_kalman_inputs<Scalar>(A, C, Q, R);
  detail::require_detectable<Scalar>(A, C, true);
  Kalman<Scalar> k;
  const MatrixX<Scalar> At = A.transpose(), Ct = C.transpose();
  try {
    k.P = dare(At, Ct, Q, R);
  } catch (const InvalidArgument& e) {
    detail::fail("Q", std::string("no stabilizing filter: ") + e.what());
  }
  const MatrixX<Scalar> Rs = Scalar(0.5) * (R + R.transpose());
  const MatrixX<Scalar> S = C * k.P * C.transpose() + Rs;
  k.gain = MatrixX<Scalar>(S.llt().solve(C * k.P)).transpose();
  k.Z = detail::symmetric_part(MatrixX<Scalar>(k.P - k.gain * C * k.P));
  k.estimator_eigenvalues = poles(MatrixX<Scalar>(A - A * k.gain * C));
  k.residual = dare_residual(At, Ct, MatrixX<Scalar>(Scalar(0.5) * (Q + Q.transpose())), Rs, k.P);
  return k;
}

#define IPEND_KALMAN_INSTANCES(PREFIX)                                                        \
  PREFIX Kalman<double> lqe<double>(const MatrixX<double>&, const MatrixArg<double>&,          \
                                    const MatrixArg<double>&, const MatrixArg<double>&);       \
  PREFIX Kalman<double> dlqe<double>(const MatrixX<double>&, const MatrixArg<double>&,         \
                                     const MatrixArg<double>&, const MatrixArg<double>&);

#ifdef IPEND_EXTERN_CONTROL
IPEND_KALMAN_INSTANCES(extern template)
#endif

}  // namespace ipend
