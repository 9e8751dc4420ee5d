// SPDX-License-Identifier: MIT
#pragma once

/// The dynamics' linear-in-parameters form, the basis of parameter identification: inverse
/// dynamics is
///   Q = M(q) q̈ + h(q, q̇) = Y(q, q̇, q̈) p
/// with the base parameters of the cart-and-chain family, for given lengths L_j, gravity g and
/// Coulomb velocity v_c,
///   p = (m, β_1 … β_n, α_1 … α_n, δ_0 … δ_n, c_0 … c_n)      (4n + 3 of them):
/// m the total mass, β_j = h_j + L_j Σ_{i>j} μ_i and α_j = Io_j + L_j² Σ_{i>j} μ_i (Model::beta,
/// Model::alpha), δ_j and c_j the friction law's coefficients (model/friction.hpp). In the absolute
/// link angles φ (coordinates.hpp)
///   T = ½ m ẋ² + Σ_j β_j cos φ_j ẋ φ̇_j + ½ Σ_j α_j φ̇_j² + Σ_{j<k} L_j β_k cos(φ_j − φ_k) φ̇_j φ̇_k,
///   V = g Σ_j β_j cos φ_j,   D = Σ_j ½ δ_j ω_j² + c_j v_c ln cosh(ω_j / v_c),
/// so the Euler–Lagrange rows are, with C_jk = L_min(j,k) β_max(j,k),
///   x:   m ẍ + Σ_j β_j (cos φ_j φ̈_j − sin φ_j φ̇_j²) + Q_0(ẋ)
///   φ_j: β_j (cos φ_j ẍ − g sin φ_j) + α_j φ̈_j + Σ_{k≠j} C_jk (cos(φ_j − φ_k) φ̈_k
///        + sin(φ_j − φ_k) φ̇_k²) + (the friction forces on φ_j),
/// each linear in p; the user's rows are Eᵀ of these. Masses, CoGs and inertias enter the motion
/// only through m, β and α: 3n + 1 such model-file fields (more with weights) for 2n + 1 numbers.

#include "ipend/core/check.hpp"
#include "ipend/core/types.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// 4n + 3: the number of base parameters of an n-link model.
inline int base_parameter_count(int links) { return 4 * links + 3; }

/// The model's base parameters p, in the order of regressor()'s columns.
template <typename Scalar, int N>
VectorX<Scalar> base_parameters(const Model<Scalar, N>& model) {
  const int n = model.links();
  VectorX<Scalar> p(base_parameter_count(n));
  p(0) = model.total_mass();
  for (int j = 1; j <= n; ++j) {
    p(j) = model.beta()(j);
    p(n + j) = model.alpha()(j);
  }
  for (int j = 0; j <= n; ++j) {
    p(2 * n + 1 + j) = model.damping()(j);
    p(3 * n + 2 + j) = model.coulomb()(j);
  }
  return p;
}

/// Y(q, v, q̈) into Y, (n + 1) × (4n + 3): Y p = rnea(model, data, q, v, qdd) with
/// p = base_parameters(model), for any p with this model's L, g, v_c and options. The simplified
/// model has no such form (its cart row is not an Euler–Lagrange row): it throws, as do wrong
/// sizes. Uses data's φ workspace; allocates nothing.
template <typename Scalar, int N, typename DQ, typename DV, typename DA, typename DY>
void regressor(const Model<Scalar, N>& model, Data<Scalar, N>& data, const Eigen::MatrixBase<DQ>& q,
               const Eigen::MatrixBase<DV>& v, const Eigen::MatrixBase<DA>& qdd,
               Eigen::MatrixBase<DY>& Y) {
  const int n = model.links(), nv = n + 1;
  if (model.simplified())
    detail::fail("model", "the simplified model has no regressor form (its cart row is m x'' = F)");
  detail::require_vector("q", q, nv);
  detail::require_vector("v", v, nv);
  detail::require_vector("qdd", qdd, nv);
  if (Y.rows() != nv || Y.cols() != base_parameter_count(n))
    detail::fail("Y", "must be " + std::to_string(nv) + " x " +
                          std::to_string(base_parameter_count(n)) + ", got " +
                          std::to_string(Y.rows()) + " x " + std::to_string(Y.cols()));
  detail::link_directions(model, data, q);
  detail::to_link_rates(model, v, data.phi_rate);
  detail::to_link_rates(model, qdd, data.phi_acc);
  const auto& S = data.sin_phi;
  const auto& C = data.cos_phi;
  const auto& w = data.phi_rate;
  const auto& dw = data.phi_acc;
  const Scalar& g = model.gravity();
  Y.setZero();
  Y(0, 0) = dw(0);
  for (int j = 1; j <= n; ++j) {
    Y(0, j) = C(j) * dw(j) - S(j) * w(j) * w(j);
    Y(j, j) += C(j) * dw(0) - g * S(j);
    Y(j, n + j) = dw(j);
    for (int k = 1; k < j; ++k) {  // the pair k < j: C_kj = L_k β_j, in column β_j of both rows
      const Scalar L = model.length()(k);
      const Scalar sin_kj = S(k) * C(j) - C(k) * S(j), cos_kj = C(k) * C(j) + S(k) * S(j);
      Y(k, j) += L * (cos_kj * dw(j) + sin_kj * w(j) * w(j));
      Y(j, j) += L * (cos_kj * dw(k) - sin_kj * w(k) * w(k));
    }
  }
  // Friction: joint j's rate ω_j acts on row j and, for relative friction, against row j − 1
  // (ω_j = φ̇_j − φ̇_{j−1}, j ≥ 2); ω_0 = ẋ on the cart row.
  for (int j = 0; j <= n; ++j) {
    const Scalar omega = friction_rate(model, w, j);
    const Scalar t = coulomb_shape(model, omega);
    Y(j, 2 * n + 1 + j) = omega;
    Y(j, 3 * n + 2 + j) = t;
    if (j >= 2 && !model.absolute_friction()) {
      Y(j - 1, 2 * n + 1 + j) = -omega;
      Y(j - 1, 3 * n + 2 + j) = -t;
    }
  }
  // Forces conjugate to (x, φ) to the user's coordinates: Eᵀ on every column.
  if (!model.uses_absolute_angles()) detail::link_rows_to_joint_torques(n, Y);
  Y.bottomRows(n) *= model.sign();
}

}  // namespace ipend
