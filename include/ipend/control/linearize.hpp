// SPDX-License-Identifier: MIT
#pragma once

/// Exact linearization of the equations of motion, output matrices and zero-order-hold
/// discretization (docs/CONTROL.md). Eigen only.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include "ipend/core/check.hpp"
#include "ipend/core/types.hpp"
#include "ipend/algorithm/derivatives.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// ż ≈ f + A (z − z*) + B (u − u*) about the operating point z* = (q*, v*), u*, with the state
/// z = (q, v) of size 2(n+1) and f = ż(z*, u*) (zero at an equilibrium). u is the model's input:
/// the cart force F, or the cart acceleration ẍ for `input: acceleration` models.
template <typename Scalar = double>
struct Linearization {
  VectorX<Scalar> q, v;  ///< the operating point z* = (q*, v*)
  Scalar u{0};           ///< the input at the operating point
  VectorX<Scalar> f;     ///< ż at the operating point: (v*, q̈(q*, v*, u*))
  MatrixX<Scalar> A;     ///< ∂ż/∂z = [0 I; ∂q̈/∂q ∂q̈/∂v], (2n+2)²
  MatrixX<Scalar> B;     ///< ∂ż/∂u = [0; ∂q̈/∂u], (2n+2)×1
};

namespace detail {

/// The body of linearize at the checked operating point lin.q, lin.v, lin.u: fills lin.f, lin.A
/// and lin.B from forward_dynamics_derivatives. One instantiation per scalar type and N, whatever
/// vector types the caller passes.
template <typename Scalar, int N>
void linearize_at(const Model<Scalar, N>& model, Linearization<Scalar>& lin) {
  const int nv = model.nv(), nz = 2 * nv;
  Data<Scalar, N> data(model);
  forward_dynamics_derivatives(model, data, lin.q, lin.v, lin.u);
  lin.A = MatrixX<Scalar>::Zero(nz, nz);
  lin.A.topRightCorner(nv, nv).setIdentity();
  lin.A.bottomLeftCorner(nv, nv) = data.dqdd_dq;
  lin.A.bottomRightCorner(nv, nv) = data.dqdd_dv;
  lin.B = MatrixX<Scalar>::Zero(nz, 1);
  lin.B.bottomRows(nv) = data.dqdd_du;
  lin.f.resize(nz);
  lin.f << lin.v, data.qdd;
}

}  // namespace detail

/// The exact Jacobians of the forward dynamics q̈ = f(q, v, u) at (q, v, u), analytic:
/// forward_dynamics_derivatives (derivatives.hpp, O(n²)), i.e.
///   force input:         ∂q̈/∂z = −M⁻¹ ∂ID/∂z,        ∂q̈/∂F = M⁻¹ e_0;
///   acceleration input:  ẍ = u, ∂θ̈/∂z = −M_θθ⁻¹ ∂ID_θ/∂z, ∂θ̈/∂u = −M_θθ⁻¹ M_θx,
/// with ID(q, v, q̈) = M(q) q̈ + h(q, v) the inverse dynamics at q̈ = f(q, v, u). In the
/// simplified model this is the linearization of the simplified equations (ẍ = F/m). The tests
/// check it against automatic differentiation through CRBA + Cholesky and against finite
/// differences. It allocates the result and one Data (it is not a hot-path function: use
/// forward_dynamics_derivatives with a preallocated Data there). Throws InvalidArgument on wrong
/// sizes or non-finite entries ("q[1]: must be finite, got nan").
template <typename Scalar, int N, typename DQ, typename DV>
Linearization<Scalar> linearize(const Model<Scalar, N>& model, const Eigen::MatrixBase<DQ>& q,
                                const Eigen::MatrixBase<DV>& v,
                                const typename Model<Scalar, N>::Scalar& u = 0) {
  detail::require_vector("q", q, model.nv());
  detail::require_vector("v", v, model.nv());
  detail::require_finite("u", u);
  Linearization<Scalar> lin;
  lin.q = q;
  lin.v = v;
  lin.u = u;
  detail::linearize_at(model, lin);
  return lin;
}

/// Linearization about a rest state (q*, v = 0) with input u* (default 0: an equilibrium when
/// q* is one, see equilibria.hpp).
template <typename Scalar, int N, typename DQ>
Linearization<Scalar> linearize(const Model<Scalar, N>& model, const Eigen::MatrixBase<DQ>& q) {
  const VectorX<Scalar> v = VectorX<Scalar>::Zero(model.nv());
  return linearize(model, q, v, Scalar(0));
}

/// y = C z + D u for measured state entries: `measured` lists indices into z = (q, v)
/// (0 = x, 1..n = θ_1..θ_n, n+1 = ẋ, n+2.. = θ̇), so C selects rows of the identity; D = 0.
template <typename Scalar = double>
struct OutputMatrices {
  MatrixX<Scalar> C;  ///< p × (2n+2)
  MatrixX<Scalar> D;  ///< p × 1, zero (the input never feeds through to a position or velocity)
};

/// C and D for the measured state entries (see OutputMatrices). Throws InvalidArgument for an
/// empty list, an index outside [0, 2n+1] ("measured[1]: must be in [0, 5], got 7") or a
/// repeated index.
template <typename Scalar, int N>
OutputMatrices<Scalar> output_matrices(const Model<Scalar, N>& model,
                                       const std::vector<int>& measured) {
  const int nz = 2 * model.nv();
  detail::require_state_indices("measured", measured, nz);
  OutputMatrices<Scalar> out;
  const int p = static_cast<int>(measured.size());
  out.C = MatrixX<Scalar>::Zero(p, nz);
  out.D = MatrixX<Scalar>::Zero(p, 1);
  for (int k = 0; k < p; ++k) {
    const int i = measured[static_cast<std::size_t>(k)];
    out.C(k, i) = Scalar(1);
  }
  return out;
}

/// The indices of the positions q = (x, θ_1..θ_n) in z: {0, 1, …, n} (cart and every angle).
template <typename Scalar, int N>
std::vector<int> measured_positions(const Model<Scalar, N>& model) {
  std::vector<int> idx(static_cast<std::size_t>(model.nv()));
  for (int i = 0; i < model.nv(); ++i) idx[static_cast<std::size_t>(i)] = i;
  return idx;
}

/// A sampled-data system z_{k+1} = Ad z_k + Bd u_k (deviations from the operating point).
template <typename Scalar = double>
struct DiscreteSystem {
  MatrixX<Scalar> A, B;
  Scalar dt{0};  ///< sample time T_s
};

/// Zero-order-hold discretization: Ad = e^{A T_s}, Bd = ∫_0^{T_s} e^{A s} ds B, both read off
/// one matrix exponential exp([A B; 0 0] T_s) (Eigen's scaling-and-squaring Padé expm).
/// Throws InvalidArgument unless A is square, B has as many rows, all entries are finite and
/// T_s > 0 is finite ("dt: must be > 0, got 0"), and when e^{A T_s} overflows ("dt: e^(A dt)
/// overflows the range of a double: the sample time is too long for this system, got 1000").
template <typename Scalar>
DiscreteSystem<Scalar> c2d(const MatrixX<Scalar>& A, const MatrixX<Scalar>& B,
                           const typename MatrixX<Scalar>::Scalar& dt) {
  const double t = value_of(dt);
  if (!(std::isfinite(t) && t > 0)) detail::fail("dt", "must be > 0, got " + format_number(t));
  if (A.rows() != A.cols())
    detail::fail(
        "A", "must be square, got " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()));
  if (B.rows() != A.rows())
    detail::fail("B",
                 "expected " + std::to_string(A.rows()) + " rows, got " + std::to_string(B.rows()));
  for (Eigen::Index i = 0; i < A.size(); ++i)
    if (!std::isfinite(value_of(A.data()[i]))) detail::fail("A", "must be finite");
  for (Eigen::Index i = 0; i < B.size(); ++i)
    if (!std::isfinite(value_of(B.data()[i]))) detail::fail("B", "must be finite");
  const Eigen::Index nz = A.rows(), m = B.cols();
  MatrixX<Scalar> aug = MatrixX<Scalar>::Zero(nz + m, nz + m);
  aug.topLeftCorner(nz, nz) = A * dt;
  aug.topRightCorner(nz, m) = B * dt;
  const MatrixX<Scalar> e = aug.exp();
  for (Eigen::Index i = 0; i < e.size(); ++i)
    if (!std::isfinite(value_of(e.data()[i])))
      detail::fail("dt",
                   "e^(A dt) overflows the range of a double: the sample time is too long "
                   "for this system, got " +
                       format_number(t));
  DiscreteSystem<Scalar> d;
  d.A = e.topLeftCorner(nz, nz);
  d.B = e.topRightCorner(nz, m);
  d.dt = dt;
  return d;
}

/// Zero-order-hold discretization of a linearization (see c2d(A, B, dt)).
template <typename Scalar>
DiscreteSystem<Scalar> c2d(const Linearization<Scalar>& lin,
                           const typename MatrixX<Scalar>::Scalar& dt) {
  return c2d(lin.A, lin.B, dt);
}

/// The double instantiations of the linearization (run-time n; the linearize wrappers for any
/// vector types are cheap, detail::linearize_at is the work) and of c2d; see
/// IPEND_CONTROL_INSTANCES in lqr.hpp (the same switch, IPEND_EXTERN_CONTROL).
#define IPEND_LINEARIZE_INSTANCES(PREFIX)                                                        \
  PREFIX void detail::linearize_at<double, Eigen::Dynamic>(const Model<double, Eigen::Dynamic>&, \
                                                           Linearization<double>&);              \
  PREFIX DiscreteSystem<double> c2d<double>(const MatrixX<double>&, const MatrixX<double>&,      \
                                            const double&);                                      \
  PREFIX DiscreteSystem<double> c2d<double>(const Linearization<double>&, const double&);

#ifdef IPEND_EXTERN_CONTROL
IPEND_LINEARIZE_INSTANCES(extern template)
#endif

}  // namespace ipend
