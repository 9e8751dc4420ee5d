// SPDX-License-Identifier: MIT
#pragma once

/// Pole placement for one input (`ipend place`, docs/CONTROL.md): the gain K (1 × n) with
/// eig(A − B K) = the requested poles, continuous or, on a zero-order-hold discretization, z-plane.
///
/// Method (not Ackermann's formula, whose controllability-matrix powers lose digits fast as n
/// grows): an orthogonal Q takes (A, b) to the controllable Hessenberg form H = Qᵀ A Q (upper
/// Hessenberg), Qᵀ b = β e₁ (a Householder reflection of b, then the Householder Hessenberg
/// reduction, which leaves e₁ alone). There b k changes row 0 only, so for every requested λ the
/// rows 1..n−1 of (H − λI) v = 0 fix the closed-loop eigenvector v by back substitution from
/// v_{n−1} = 1 (the subdiagonal is nonzero: controllable), and row 0 gives k v = (H − λI)₀ v / β.
/// A pole repeated m times gets a Jordan chain, (H − b k − λI) v_{j+1} = v_j (a single input
/// leaves one Jordan block per eigenvalue). The n conditions k V = w give k (complex LU); K = k Qᵀ.
/// O(n³). The accuracy is that of the placement problem itself (the conditioning of V).

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Householder>
#include <Eigen/LU>
#include <Eigen/QR>

#include "ipend/control/lqr.hpp"
#include "ipend/core/check.hpp"

namespace ipend {

/// A placed gain: K (1 × n) and the eigenvalues of A − B K as poles() sorts them; placement_error
/// the largest distance of a requested pole to its match among them (matched greedily, nearest
/// first), relative to max(1, |pole|).
template <typename Scalar = double>
struct Placement {
  MatrixX<Scalar> K;
  VectorXc<Scalar> closed_loop_eigenvalues;
  Scalar placement_error{0};
};

namespace detail {

/// The largest distance of each requested pole to a distinct computed eigenvalue (nearest pairs
/// first), relative to max(1, |requested|).
template <typename Scalar>
Scalar pole_mismatch(const VectorXc<Scalar>& wanted, const VectorXc<Scalar>& got) {
  using std::abs;
  std::vector<bool> used(static_cast<std::size_t>(got.size()), false);
  Scalar worst(0);
  for (Eigen::Index i = 0; i < wanted.size(); ++i) {
    Eigen::Index best = -1;
    Scalar best_distance = std::numeric_limits<Scalar>::infinity();
    for (Eigen::Index j = 0; j < got.size(); ++j)
      if (!used[static_cast<std::size_t>(j)] && abs(got(j) - wanted(i)) < best_distance) {
        best_distance = abs(got(j) - wanted(i));
        best = j;
      }
    if (best < 0) return std::numeric_limits<Scalar>::infinity();
    used[static_cast<std::size_t>(best)] = true;
    worst = std::max(worst, best_distance / std::max(Scalar(1), Scalar(abs(wanted(i)))));
  }
  return worst;
}

}  // namespace detail

/// The gain K with eig(A − B K) = poles for a single input b = B (n × 1). Poles: n numbers,
/// complex ones with their conjugates (as many of each). Throws InvalidArgument naming the
/// argument for bad sizes, non-finite entries, a pole without its conjugate, more or fewer poles
/// than states, an uncontrollable pair (with the dimension of its controllable subspace), and a
/// placement the arithmetic cannot achieve (the computed A − B K's eigenvalues further than
/// 1e-4 relative from the requested ones: poles too close to each other for this system).
template <typename Scalar>
Placement<Scalar> place(const MatrixX<Scalar>& A, const MatrixArg<Scalar>& B,
                        const typename Eigen::internal::remove_all<VectorXc<Scalar>>::type& poles_wanted) {
  using std::abs;
  using Cx = std::complex<Scalar>;
  detail::require_square("A", A);
  const Eigen::Index n = A.rows();
  detail::require_matrix("B", B, n);
  if (B.cols() != 1)
    detail::fail("B", "place handles one input (B with 1 column), got " +
                          detail::shape(B.rows(), B.cols()));
  if (poles_wanted.size() != n)
    detail::fail("poles", "expected " + std::to_string(n) + " (one per state), got " +
                              std::to_string(poles_wanted.size()));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Cx p = poles_wanted(i);
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag()))
      detail::fail("poles", "entry " + std::to_string(i) + " must be finite");
    if (p.imag() == Scalar(0)) continue;
    Eigen::Index same = 0, conjugates = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      same += poles_wanted(j) == p;
      conjugates += poles_wanted(j) == std::conj(p);
    }
    if (same != conjugates)
      detail::fail("poles", "the complex pole " + format_number(p.real()) +
                                (p.imag() > 0 ? "+" : "") + format_number(p.imag()) +
                                "i needs its conjugate (as often): the gain is real");
  }
  // Controllable Hessenberg form: Q0 reflects b onto β e₁, P reduces Q0ᵀ A Q0 to Hessenberg.
  const Eigen::HouseholderQR<MatrixX<Scalar>> qr(B);
  const MatrixX<Scalar> Q0 = qr.householderQ();
  const Scalar beta = qr.matrixQR()(0, 0);
  const MatrixX<Scalar> A1 = Q0.transpose() * A * Q0;
  MatrixX<Scalar> H = A1, Q = Q0;
  if (n > 1) {
    const Eigen::HessenbergDecomposition<MatrixX<Scalar>> hd(A1);
    H = hd.matrixH();
    Q = Q0 * MatrixX<Scalar>(hd.matrixQ());
  }
  const Scalar tol = Scalar(1e-9) * std::max(Scalar(A.norm()), Scalar(B.norm()));
  Eigen::Index controllable = abs(beta) > tol ? 1 : 0;
  while (controllable > 0 && controllable < n && abs(H(controllable, controllable - 1)) > tol)
    ++controllable;
  if (controllable < n)
    detail::fail("A, B", "not controllable (controllable subspace of dimension " +
                             std::to_string(controllable) + " of " + std::to_string(n) +
                             "): its other modes cannot be moved by the input");
  // The conditions k v = w of every requested pole (Jordan chains for repeated ones).
  MatrixXc<Scalar> V(n, n);
  VectorXc<Scalar> w(n);
  VectorXc<Scalar> v(n), previous(n);
  std::vector<bool> done(static_cast<std::size_t>(n), false);
  Eigen::Index column = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (done[static_cast<std::size_t>(i)]) continue;
    const Cx lambda = poles_wanted(i);
    for (Eigen::Index j = i; j < n; ++j) {
      if (done[static_cast<std::size_t>(j)] || poles_wanted(j) != lambda) continue;
      done[static_cast<std::size_t>(j)] = true;
      const bool chained = j != i;  // (H − b k − λI) v = previous, else = 0
      v.setZero();
      v(n - 1) = chained ? Cx(0) : Cx(1);
      for (Eigen::Index r = n - 1; r >= 1; --r) {
        Cx s = chained ? previous(r) : Cx(0);
        for (Eigen::Index c = r; c < n; ++c) s -= (H(r, c) - (c == r ? lambda : Cx(0))) * v(c);
        v(r - 1) = s / H(r, r - 1);
      }
      Cx row0 = chained ? -previous(0) : Cx(0);
      for (Eigen::Index c = 0; c < n; ++c) row0 += (H(0, c) - (c == 0 ? lambda : Cx(0))) * v(c);
      // Scaled to unit size: k v = w holds for any scale, and the chain goes on from this v.
      const Scalar scale = v.cwiseAbs().maxCoeff();
      v /= scale;
      V.col(column) = v;
      w(column) = row0 / (beta * scale);
      previous = v;
      ++column;
    }
  }
  const Eigen::PartialPivLU<MatrixXc<Scalar>> lu(V.transpose());
  const VectorXc<Scalar> k = lu.solve(w);
  Placement<Scalar> p;
  p.K = k.real().transpose() * Q.transpose();
  p.closed_loop_eigenvalues = poles(MatrixX<Scalar>(A - B * p.K));
  p.placement_error = detail::pole_mismatch(poles_wanted, p.closed_loop_eigenvalues);
  if (!p.K.allFinite() || !(p.placement_error <= Scalar(1e-4)))
    detail::fail("poles", "cannot be placed accurately for this system (the closed loop's "
                          "eigenvalues are off by " +
                              format_number(static_cast<double>(p.placement_error)) +
                              " relative): poles too close to each other, or the system is "
                              "nearly uncontrollable");
  return p;
}

#define IPEND_PLACE_INSTANCES(PREFIX)                                                     \
  PREFIX Placement<double> place<double>(const MatrixX<double>&, const MatrixArg<double>&, \
                                         const VectorXc<double>&);

#ifdef IPEND_EXTERN_CONTROL
IPEND_PLACE_INSTANCES(extern template)
#endif

}  // namespace ipend
