// SPDX-License-Identifier: MIT
#pragma once

/// Linear analysis and LQR design for ẋ = A x + B u (or x_{k+1} = A x_k + B u_k):
/// open-loop poles, controllability and observability with rank tolerances and singular values,
/// Lyapunov and Riccati equations, continuous- and discrete-time LQR (docs/CONTROL.md). Eigen only.
///
/// Methods: the continuous algebraic Riccati equation (CARE) by the Schur method on the
/// Hamiltonian matrix (Laub 1979), with the complex Schur form reordered by Givens swaps of
/// adjacent diagonal entries so the stable eigenvalues come first, followed by Newton–Kleinman
/// refinement steps (each a Lyapunov equation solved by Bartels–Stewart on a complex Schur form);
/// the discrete one (DARE) by the structure-preserving doubling algorithm (SDA, Chu, Fan & Lin
/// 2005), which converges quadratically whenever the stabilizing solution exists.

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "ipend/core/check.hpp"
#include "ipend/core/matrix_check.hpp"
#include "ipend/core/types.hpp"

namespace ipend {

template <typename Scalar>
using VectorXc = Eigen::Matrix<std::complex<Scalar>, Eigen::Dynamic, 1>;
template <typename Scalar>
using MatrixXc = Eigen::Matrix<std::complex<Scalar>, Eigen::Dynamic, Eigen::Dynamic>;

/// MatrixX<Scalar> in a non-deduced context: only A fixes Scalar, so B, Q, R, C may be any Eigen
/// expression (e.g. `Eigen::MatrixXd::Constant(1, 1, r)`, `q.asDiagonal()`).
template <typename Scalar>
using MatrixArg = typename Eigen::internal::remove_all<MatrixX<Scalar>>::type;

namespace detail {

/// Exchanges the adjacent diagonal entries k, k+1 of the upper triangular T = Uᴴ H U by a
/// unitary rotation G whose first column is the eigenvector (t12, t22 − t11) of the 2×2 block:
/// T ← Gᴴ T G on rows/columns k, k+1, U ← U G (the complex analogue of LAPACK's ztrexc).
template <typename Scalar>
void swap_schur(MatrixXc<Scalar>& T, MatrixXc<Scalar>& U, Eigen::Index k) {
  using C = std::complex<Scalar>;
  const C t11 = T(k, k), t22 = T(k + 1, k + 1);
  C a = T(k, k + 1), b = t22 - t11;
  const Scalar r = std::sqrt(std::norm(a) + std::norm(b));
  if (r == Scalar(0)) return;  // equal eigenvalues and no coupling: nothing to exchange
  a /= r;
  b /= r;
  Eigen::Matrix<C, 2, 2> G;
  G << a, -std::conj(b), b, std::conj(a);
  T.middleCols(k, 2) = T.middleCols(k, 2) * G;
  T.middleRows(k, 2) = G.adjoint() * T.middleRows(k, 2);
  U.middleCols(k, 2) = U.middleCols(k, 2) * G;
  T(k + 1, k) = C(0);
  T(k, k) = t22;
  T(k + 1, k + 1) = t11;
}

/// Complex Schur form H = U T Uᴴ reordered so the eigenvalues with Re λ < 0 (continuous) or
/// |λ| < 1 (discrete) lead; returns how many there are.
template <typename Scalar>
Eigen::Index ordered_schur(const MatrixX<Scalar>& H, bool discrete, MatrixXc<Scalar>& T,
                           MatrixXc<Scalar>& U) {
  const Eigen::ComplexSchur<MatrixXc<Scalar>> cs(H.template cast<std::complex<Scalar>>());
  if (cs.info() != Eigen::Success) fail("Riccati", "the Schur decomposition did not converge");
  T = cs.matrixT();
  U = cs.matrixU();
  Eigen::Index lead = 0;
  for (Eigen::Index k = 0; k < T.rows(); ++k) {
    const std::complex<Scalar> l = T(k, k);
    if (discrete ? std::abs(l) < Scalar(1) : l.real() < Scalar(0)) {
      for (Eigen::Index j = k; j > lead; --j) swap_schur(T, U, j - 1);
      ++lead;
    }
  }
  return lead;
}

/// Solves Aᵀ X + X A + C = 0 by Bartels–Stewart on the complex Schur form A = U T Uᴴ:
/// Tᴴ Y + Y T = −Uᴴ C U column by column (forward substitution), X = U Y Uᴴ. Needs
/// λ̄_i + λ_j ≠ 0 for all eigenvalue pairs (true for a stable A).
template <typename Scalar>
MatrixX<Scalar> lyapunov_unchecked(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& C) {
  using Cx = std::complex<Scalar>;
  const Eigen::ComplexSchur<MatrixXc<Scalar>> cs(A.template cast<Cx>());
  if (cs.info() != Eigen::Success) fail("A", "the Schur decomposition did not converge");
  const MatrixXc<Scalar>& T = cs.matrixT();
  const MatrixXc<Scalar>& U = cs.matrixU();
  const Eigen::Index m = A.rows();
  const MatrixXc<Scalar> F = -(U.adjoint() * C.template cast<Cx>() * U);
  MatrixXc<Scalar> Y(m, m);
  const MatrixXc<Scalar> Th = T.adjoint();
  for (Eigen::Index j = 0; j < m; ++j) {
    VectorXc<Scalar> rhs = F.col(j);
    if (j > 0) rhs.noalias() -= Y.leftCols(j) * T.col(j).head(j);
    MatrixXc<Scalar> L = Th;
    L.diagonal().array() += T(j, j);
    Y.col(j) = L.template triangularView<Eigen::Lower>().solve(rhs);
  }
  return symmetric_part(MatrixX<Scalar>((U * Y * U.adjoint()).real()));
}

template <typename Scalar>
Scalar norm_or_one(const MatrixX<Scalar>& m) {
  return std::max(Scalar(1), Scalar(m.norm()));
}

}  // namespace detail

/// Eigenvalues of a square matrix (the open-loop poles of ẋ = A x), sorted by descending real
/// part, then descending imaginary part.
template <typename Scalar>
VectorXc<Scalar> poles(const MatrixX<Scalar>& A) {
  detail::require_square("A", A);
  const Eigen::EigenSolver<MatrixX<Scalar>> es(A, false);
  if (es.info() != Eigen::Success) detail::fail("A", "the eigenvalue solver did not converge");
  VectorXc<Scalar> l = es.eigenvalues();
  std::sort(l.data(), l.data() + l.size(),
            [](const std::complex<Scalar>& a, const std::complex<Scalar>& b) {
              return a.real() != b.real() ? a.real() > b.real() : a.imag() > b.imag();
            });
  return l;
}

/// Controllable (observable) subspace test of (A, B) (or (A, C)) and how close it is to failing.
template <typename Scalar = double>
struct RankTest {
  int rank = 0;       ///< dimension of the controllable (observable) subspace
  int size = 0;       ///< state dimension
  bool full = false;  ///< rank == size: controllable (observable)
  /// Singular values, descending, of the Krylov matrix [B, AB, …, A^{size−1}B] with every
  /// column scaled to unit length (scale-free; empty when that matrix would exceed 4e6 entries).
  VectorX<Scalar> singular_values;
  /// PBH margins σ_min([A − λI, B]) for every eigenvalue λ of A (same order as `eigenvalues`):
  /// a mode λ is uncontrollable iff its margin is 0 (empty for size > 100).
  VectorX<Scalar> mode_margins;
  VectorXc<Scalar> eigenvalues;  ///< of A, as poles()
  Scalar tolerance{0};  ///< absolute threshold used for the rank: tol·max(‖A‖, ‖B‖)
};

/// Controllability of (A, B): the rank by the orthogonal staircase algorithm (each new Krylov
/// block A V_k is orthogonalized against the basis so far and its SVD keeps the directions with
/// singular value > tol·max(‖A‖_F, ‖B‖_F)), plus the diagnostic singular values and PBH margins
/// of RankTest. Throws InvalidArgument on sizes, non-finite entries or tol ∉ (0, 1).
template <typename Scalar>
RankTest<Scalar> controllability(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                                 double tol = 1e-9) {
  using std::sqrt;
  detail::require_square("A", A);
  detail::require_matrix("B", B, A.rows());
  if (!(tol > 0 && tol < 1)) detail::fail("tol", "must be in (0, 1), got " + format_number(tol));
  const Eigen::Index m = A.rows(), p = B.cols();
  RankTest<Scalar> r;
  r.size = static_cast<int>(m);
  r.tolerance = Scalar(tol) * std::max(Scalar(A.norm()), Scalar(B.norm()));
  MatrixX<Scalar> V(m, 0), W = B;
  while (V.cols() < m) {
    for (int pass = 0; pass < 2 && V.cols() > 0; ++pass) W -= V * (V.transpose() * W);
    const Eigen::JacobiSVD<MatrixX<Scalar>> svd(W, Eigen::ComputeThinU);
    Eigen::Index keep = 0;
    while (keep < svd.singularValues().size() && keep + V.cols() < m &&
           svd.singularValues()(keep) > r.tolerance)
      ++keep;
    if (keep == 0) break;
    const MatrixX<Scalar> fresh = svd.matrixU().leftCols(keep);
    V.conservativeResize(m, V.cols() + keep);
    V.rightCols(keep) = fresh;
    W = A * fresh;
  }
  r.rank = static_cast<int>(V.cols());
  r.full = r.rank == r.size;
  r.eigenvalues = poles(A);
  if (m * m * p <= 4000000) {
    MatrixX<Scalar> K(m, m * p);
    MatrixX<Scalar> blk = B;
    for (Eigen::Index k = 0; k < m; ++k) {
      for (Eigen::Index j = 0; j < p; ++j) {
        const Scalar nrm = blk.col(j).norm();
        if (nrm > Scalar(0)) blk.col(j) /= nrm;
      }
      K.middleCols(k * p, p) = blk;
      blk = A * blk;
    }
    r.singular_values = Eigen::JacobiSVD<MatrixX<Scalar>>(K).singularValues();
  }
  if (m <= 100) {
    using Cx = std::complex<Scalar>;
    r.mode_margins.resize(m);
    MatrixXc<Scalar> P(m, m + p);
    P.rightCols(p) = B.template cast<Cx>();
    for (Eigen::Index i = 0; i < m; ++i) {
      P.leftCols(m) = A.template cast<Cx>();
      P.leftCols(m).diagonal().array() -= r.eigenvalues(i);
      r.mode_margins(i) = Eigen::JacobiSVD<MatrixXc<Scalar>>(P).singularValues()(m - 1);
    }
  }
  return r;
}

/// Observability of (A, C): controllability of the dual pair (Aᵀ, Cᵀ) (margins σ_min([A − λI; C])).
template <typename Scalar>
RankTest<Scalar> observability(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& C,
                               double tol = 1e-9) {
  detail::require_square("A", A);
  if (C.cols() != A.rows())
    detail::fail("C", "expected " + std::to_string(A.rows()) + " columns, got " +
                          detail::shape(C.rows(), C.cols()));
  return controllability(MatrixX<Scalar>(A.transpose()), MatrixX<Scalar>(C.transpose()), tol);
}

/// Solves the Lyapunov equation Aᵀ X + X A + C = 0 for symmetric X (A stable: unique).
/// Throws InvalidArgument on sizes, non-finite entries, or an eigenvalue pair with λ̄_i + λ_j ≈ 0.
template <typename Scalar>
MatrixX<Scalar> lyapunov(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& C) {
  detail::require_square("A", A);
  detail::require_matrix("C", C, A.rows(), A.rows());
  const VectorXc<Scalar> l = poles(A);
  const Scalar scale = detail::norm_or_one(A);
  for (Eigen::Index i = 0; i < l.size(); ++i)
    for (Eigen::Index j = 0; j < l.size(); ++j)
      if (std::abs(std::conj(l(i)) + l(j)) <= Scalar(1e-12) * scale)
        detail::fail("A", "has eigenvalues λ_i, λ_j with conj(λ_i) + λ_j = 0: no unique solution");
  return detail::lyapunov_unchecked(A, C);
}

/// ‖Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q‖_F / max(1, ‖Q‖_F + 2‖A‖_F‖X‖_F + ‖BR⁻¹Bᵀ‖_F‖X‖_F²): the
/// relative residual of the CARE.
template <typename Scalar>
Scalar care_residual(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                     const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R,
                     const MatrixArg<Scalar>& X) {
  const MatrixX<Scalar> G = B * R.llt().solve(B.transpose());
  const MatrixX<Scalar> res = A.transpose() * X + X * A - X * G * X + Q;
  const Scalar xn = X.norm();
  return res.norm() /
         std::max(Scalar(1), Scalar(Q.norm() + 2 * A.norm() * xn + G.norm() * xn * xn));
}

/// ‖Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q‖_F / max(1, ‖Q‖_F + ‖X‖_F + ‖A‖_F²‖X‖_F):
/// the relative residual of the DARE.
template <typename Scalar>
Scalar dare_residual(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                     const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R,
                     const MatrixArg<Scalar>& X) {
  const MatrixX<Scalar> BtXA = B.transpose() * X * A;
  const MatrixX<Scalar> S = R + B.transpose() * X * B;
  const MatrixX<Scalar> res =
      A.transpose() * X * A - X - BtXA.transpose() * S.llt().solve(BtXA) + Q;
  const Scalar an = A.norm(), xn = X.norm();
  return res.norm() / std::max(Scalar(1), Scalar(Q.norm() + xn + an * an * xn));
}

/// An LQR design: u = −K x minimizes ∫ xᵀQx + uᵀRu dt (or Σ xᵀQx + uᵀRu).
template <typename Scalar = double>
struct Lqr {
  MatrixX<Scalar> K;  ///< gain, inputs × states
  MatrixX<Scalar> X;  ///< stabilizing solution of the Riccati equation (symmetric, ≥ 0)
  VectorXc<Scalar> closed_loop_eigenvalues;  ///< of A − B K, as poles()
  Scalar residual{0};                        ///< care_residual / dare_residual of X
};

namespace detail {
template <typename Scalar>
void check_lqr_inputs(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                      const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R, MatrixX<Scalar>& Qs,
                      MatrixX<Scalar>& Rs) {
  require_square("A", A);
  require_matrix("B", B, A.rows());
  require_matrix("Q", Q, A.rows(), A.rows());
  require_matrix("R", R, B.cols(), B.cols());
  Qs = require_symmetric("Q", Q, false);
  Rs = require_symmetric("R", R, true);
}
}  // namespace detail

/// Stabilizing solution X of the CARE Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0 (A − BR⁻¹BᵀX stable).
///
/// Schur method: the Hamiltonian H = [A −G; −Q −Aᵀ], G = B R⁻¹ Bᵀ, is brought to an ordered
/// complex Schur form with its m stable eigenvalues first; the leading m Schur vectors [U1; U2]
/// span the stable invariant subspace and X = U2 U1⁻¹. Up to three Newton–Kleinman steps
/// (A_c = A − G X; A_cᵀ X⁺ + X⁺ A_c + Q + X G X = 0) then refine X while they lower the residual.
/// Throws InvalidArgument on bad sizes/values (Q ≥ 0, R > 0 symmetric), and when no stabilizing
/// solution exists ((A, B) not stabilizable or (Q, A) with a mode on the imaginary axis not
/// detectable: H has eigenvalues with |Re λ| ≤ 1e-7·max(1, ‖H‖_F), or the closed loop is not
/// stable by that margin).
template <typename Scalar>
MatrixX<Scalar> care(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                     const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R) {
  MatrixX<Scalar> Qs, Rs;
  detail::check_lqr_inputs(A, B, Q, R, Qs, Rs);
  const Eigen::Index m = A.rows();
  const MatrixX<Scalar> G = B * Rs.llt().solve(B.transpose());
  // Balanced when G and Q differ by more than ~10^4 in norm (R ≪ Q, as in a Kalman filter of
  // precise sensors): diag(I, tI)⁻¹ H diag(I, tI) has the blocks −t G and −Q / t and the same
  // eigenvalues, with t a power of two near √(‖Q‖/‖G‖) (exact arithmetic); its solution is X / t.
  // Unbalanced, ‖H‖ is G's and the axis test below would take well-separated eigenvalues for
  // ones on the imaginary axis.
  Scalar t(1);
  {
    using std::log2;
    using std::round;
    const Scalar g = G.norm(), q = Qs.norm();
    if (g > Scalar(0) && q > Scalar(0)) {
      const Scalar e = round(Scalar(0.5) * log2(q / g));
      if (std::abs(e) >= Scalar(7)) t = std::ldexp(Scalar(1), static_cast<int>(e));
    }
  }
  MatrixX<Scalar> H(2 * m, 2 * m);
  H << A, -t * G, -Qs / t, -A.transpose();
  MatrixXc<Scalar> T, U;
  const Eigen::Index stable = detail::ordered_schur(H, false, T, U);
  const char* no_solution =
      "no stabilizing solution: the Hamiltonian has eigenvalues on the imaginary axis ((A, B) "
      "not stabilizable, or a mode on the imaginary axis that Q does not weight)";
  if (stable != m) detail::fail("Riccati", no_solution);
  // Eigenvalues within 1e-7·‖H‖ of the imaginary axis are taken to be on it (a defective
  // eigenvalue there is perturbed by O(√ε‖H‖) in floating point).
  const Scalar axis = Scalar(1e-7) * detail::norm_or_one(H);
  for (Eigen::Index k = 0; k < 2 * m; ++k)
    if (std::abs(T(k, k).real()) <= axis) detail::fail("Riccati", no_solution);
  const Eigen::PartialPivLU<MatrixXc<Scalar>> lu(U.topLeftCorner(m, m).transpose());
  if (!(lu.rcond() > Scalar(100) * std::numeric_limits<Scalar>::epsilon()))
    detail::fail("Riccati", no_solution);
  const MatrixXc<Scalar> Xc = lu.solve(U.bottomLeftCorner(m, m).transpose()).transpose();
  MatrixX<Scalar> X = detail::symmetric_part(MatrixX<Scalar>(t * Xc.real()));
  Scalar res = care_residual(A, B, Qs, Rs, X);
  for (int it = 0; it < 3 && res > Scalar(0); ++it) {
    const MatrixX<Scalar> Ac = A - G * X;
    if (poles(Ac)(0).real() >= Scalar(0)) break;
    const MatrixX<Scalar> Xn = detail::lyapunov_unchecked(Ac, MatrixX<Scalar>(Qs + X * G * X));
    const Scalar rn = care_residual(A, B, Qs, Rs, Xn);
    if (!(rn < res)) break;
    X = Xn;
    res = rn;
  }
  if (!(res < Scalar(1e-6)) || !(poles(MatrixX<Scalar>(A - G * X))(0).real() < -axis))
    detail::fail("Riccati", no_solution);
  return X;
}

/// Stabilizing solution X of the DARE Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0.
///
/// Structure-preserving doubling (SDA): A_0 = A, G_0 = B R⁻¹ Bᵀ, H_0 = Q,
///   W = I + G_k H_k,  A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
///   H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k,
/// H_k → X quadratically (W is always invertible: G, H ≥ 0). Stops when H no longer changes
/// (relative 10 ε) or after 100 steps. Throws InvalidArgument on bad input and when no
/// stabilizing solution exists (no convergence, residual > 1e-6, or a closed-loop eigenvalue
/// with |λ| ≥ 1 − 1e-10: a mode on the unit circle that Q does not weight stays there).
template <typename Scalar>
MatrixX<Scalar> dare(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                     const MatrixArg<Scalar>& Q, const MatrixArg<Scalar>& R) {
  MatrixX<Scalar> Qs, Rs;
  detail::check_lqr_inputs(A, B, Q, R, Qs, Rs);
  const Eigen::Index m = A.rows();
  const char* no_solution =
      "no stabilizing solution ((A, B) not stabilizable, or a mode on the unit circle that Q "
      "does not weight)";
  MatrixX<Scalar> Ak = A, Gk = B * Rs.llt().solve(B.transpose()), Hk = Qs;
  const MatrixX<Scalar> I = MatrixX<Scalar>::Identity(m, m);
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    const Eigen::PartialPivLU<MatrixX<Scalar>> W(I + Gk * Hk);
    const MatrixX<Scalar> WA = W.solve(Ak), WG = W.solve(Gk);
    const MatrixX<Scalar> Hn =
        detail::symmetric_part(MatrixX<Scalar>(Hk + Ak.transpose() * Hk * WA));
    Gk = detail::symmetric_part(MatrixX<Scalar>(Gk + Ak * WG * Ak.transpose()));
    Ak = Ak * WA;
    if (!Hn.allFinite()) detail::fail("Riccati", no_solution);
    converged = (Hn - Hk).norm() <= Scalar(10) * std::numeric_limits<Scalar>::epsilon() * Hn.norm();
    Hk = Hn;
  }
  if (!converged) detail::fail("Riccati", no_solution);
  const MatrixX<Scalar> S = Rs + B.transpose() * Hk * B;
  const MatrixX<Scalar> K = S.llt().solve(B.transpose() * Hk * A);
  if (!(dare_residual(A, B, Qs, Rs, Hk) < Scalar(1e-6)) ||
      !(poles(MatrixX<Scalar>(A - B * K)).cwiseAbs().maxCoeff() < Scalar(1) - Scalar(1e-10)))
    detail::fail("Riccati", no_solution);
  return Hk;
}

/// Continuous-time LQR: K = R⁻¹ Bᵀ X with X = care(A, B, Q, R); u = −K x (about the operating
/// point: u = u* − K (z − z*)).
template <typename Scalar>
Lqr<Scalar> lqr(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B, const MatrixArg<Scalar>& Q,
                const MatrixArg<Scalar>& R) {
  Lqr<Scalar> l;
  l.X = care(A, B, Q, R);
  const MatrixX<Scalar> Rs = Scalar(0.5) * (R + R.transpose());
  l.K = Rs.llt().solve(B.transpose() * l.X);
  l.closed_loop_eigenvalues = poles(MatrixX<Scalar>(A - B * l.K));
  l.residual = care_residual(A, B, MatrixX<Scalar>(Scalar(0.5) * (Q + Q.transpose())), Rs, l.X);
  return l;
}

/// Discrete-time LQR: K = (R + Bᵀ X B)⁻¹ Bᵀ X A with X = dare(A, B, Q, R); u_k = −K x_k.
template <typename Scalar>
Lqr<Scalar> dlqr(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B, const MatrixArg<Scalar>& Q,
                 const MatrixArg<Scalar>& R) {
  Lqr<Scalar> l;
  l.X = dare(A, B, Q, R);
  const MatrixX<Scalar> Rs = Scalar(0.5) * (R + R.transpose());
  l.K = MatrixX<Scalar>(Rs + B.transpose() * l.X * B).llt().solve(B.transpose() * l.X * A);
  l.closed_loop_eigenvalues = poles(MatrixX<Scalar>(A - B * l.K));
  l.residual = dare_residual(A, B, MatrixX<Scalar>(Scalar(0.5) * (Q + Q.transpose())), Rs, l.X);
  return l;
}

/// The double instantiations of the functions above, for programs that compile them once in
/// one translation unit: `IPEND_CONTROL_INSTANCES(template)` there, and IPEND_EXTERN_CONTROL
/// defined everywhere else (ipend's own CLI, tests and examples do this through the CMake target
/// ipend_control_instances; the Eigen eigen-, Schur- and SVD-solvers behind them dominate the
/// compile time of every file that uses them). Users of the header need neither.
#define IPEND_CONTROL_INSTANCES(PREFIX)                                                           \
  PREFIX VectorXc<double> poles<double>(const MatrixX<double>&);                                  \
  PREFIX RankTest<double> controllability<double>(const MatrixX<double>&,                         \
                                                  const MatrixArg<double>&, double);              \
  PREFIX RankTest<double> observability<double>(const MatrixX<double>&, const MatrixArg<double>&, \
                                                double);                                          \
  PREFIX MatrixX<double> lyapunov<double>(const MatrixX<double>&, const MatrixArg<double>&);      \
  PREFIX double care_residual<double>(const MatrixX<double>&, const MatrixArg<double>&,           \
                                      const MatrixArg<double>&, const MatrixArg<double>&,         \
                                      const MatrixArg<double>&);                                  \
  PREFIX double dare_residual<double>(const MatrixX<double>&, const MatrixArg<double>&,           \
                                      const MatrixArg<double>&, const MatrixArg<double>&,         \
                                      const MatrixArg<double>&);                                  \
  PREFIX MatrixX<double> care<double>(const MatrixX<double>&, const MatrixArg<double>&,           \
                                      const MatrixArg<double>&, const MatrixArg<double>&);        \
  PREFIX MatrixX<double> dare<double>(const MatrixX<double>&, const MatrixArg<double>&,           \
                                      const MatrixArg<double>&, const MatrixArg<double>&);        \
  PREFIX Lqr<double> lqr<double>(const MatrixX<double>&, const MatrixArg<double>&,                \
                                 const MatrixArg<double>&, const MatrixArg<double>&);             \
  PREFIX Lqr<double> dlqr<double>(const MatrixX<double>&, const MatrixArg<double>&,               \
                                  const MatrixArg<double>&, const MatrixArg<double>&);

#ifdef IPEND_EXTERN_CONTROL
IPEND_CONTROL_INSTANCES(extern template)
#endif

}  // namespace ipend
