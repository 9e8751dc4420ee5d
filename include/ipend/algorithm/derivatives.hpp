// SPDX-License-Identifier: MIT
#pragma once

/// Analytic derivatives of the inverse and forward dynamics, O(n²) and allocation-free
/// (docs/DERIVATIVES.md).
///
/// In (x, φ), φ the absolute angles, the inverse dynamics of lagrangian_form.hpp reads
///   τ_0 = m ẍ + Σ_k β_k (cos φ_k φ̈_k − sin φ_k φ̇_k²) + δ_0 ẋ,
///   τ_j = β_j cos φ_j ẍ + α_j φ̈_j + Σ_{k≠j} α_jk (cos(φ_j − φ_k) φ̈_k + sin(φ_j − φ_k) φ̇_k²)
///         − g β_j sin φ_j + ∂D/∂φ̇_j,
/// so every entry of G = ∂τ/∂(x, φ) and H = ∂τ/∂(ẋ, φ̇) is a product of one factor of row j and
/// one of column k. With P_k = cos φ_k φ̈_k − sin φ_k φ̇_k², R_k = sin φ_k φ̈_k + cos φ_k φ̇_k²:
///   G_0k = −β_k R_k,  G_jk = α_jk (sin φ_j P_k − cos φ_j R_k)  (k ≠ j),
///   G_jj = −β_j sin φ_j ẍ − g β_j cos φ_j − Σ_{k≠j} G_jk,  G_·0 = 0 (x is cyclic),
///   H_00 = δ_0,  H_0k = −2 β_k sin φ_k φ̇_k,  H_jk = 2 α_jk sin(φ_j − φ_k) φ̇_k (k ≠ j),
///   H_jj = 0, plus the friction matrix ∂²D/∂φ̇² (tridiagonal for relative friction).
/// In user coordinates (q = E⁻¹ (x, φ − φ_ref), E = diag(1, s P), P = I or lower ones):
///   ∂τ_q/∂q = Eᵀ G E,  ∂τ_q/∂v = Eᵀ H E,
///   ∂q̈/∂q = −E⁻¹ M_φ⁻¹ G E,  ∂q̈/∂v = −E⁻¹ M_φ⁻¹ H E,  ∂q̈/∂F = E⁻¹ M_φ⁻¹ e_0,
/// and with a known cart acceleration (input: acceleration, ẍ = u; the simplified model,
/// ẍ = F/m) the link rows alone: ∂φ̈/∂z = −A⁻¹ G_links, ∂φ̈/∂u = −A⁻¹ b ∂ẍ/∂u (A = M_φ's link
/// block, b its cart coupling). M_φ⁻¹ is applied to all 2n + 3 columns at once with the
/// articulated-body factorization of aba.hpp (the inward pass's d_i, U_i, shifts e_i depend on q
/// only): O(n) per column, so O(n²) in all, and each step is one row operation over the columns.

#include "ipend/algorithm/articulated.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/algorithm/forward_dynamics.hpp"
#include "ipend/algorithm/lagrangian_form.hpp"
#include "ipend/model/model.hpp"

namespace ipend {
namespace detail {

/// n + 1 rows of a row-major array, row i at data + i·stride: a block of a wider matrix.
template <typename Scalar>
struct RowView {
  Scalar* data;
  Eigen::Index stride;
  Scalar* row(int i) const { return data + i * stride; }
  Scalar& operator()(int i, int j) const { return data[i * stride + j]; }
};

/// G E and H E (see above): the inverse-dynamics derivatives with rows conjugate to (x, φ) and
/// columns in user coordinates, at data.sin_phi/cos_phi, data.phi_rate (ẋ, φ̇) and
/// data.phi_acc (ẍ, φ̈); row 0 is zero in the simplified model (τ_0 = m ẍ there).
/// Absolute angles: (G E)_jk = s G_jk. Relative angles, where column κ is s Σ_{k≥κ} of the
/// columns of G, the suffix sums are taken of the column terms, not of the matrix:
///   κ > j:  s (L_j sin φ_j Σ_{k≥κ} β_k P_k − L_j cos φ_j Σ_{k≥κ} β_k R_k),
///   κ ≤ j:  s (β_j cos φ_j (Σ_{k<κ} L_k R_k − g) − β_j sin φ_j (ẍ + Σ_{k<κ} L_k P_k))
/// (for κ ≤ j the sums over k > j cancel against G_jj), and likewise for H, whose diagonal is
/// zero: for κ ≤ j, s (β_j sin φ_j Σ_{κ≤k<j} 2 L_k cos φ_k φ̇_k − β_j cos φ_j Σ_{κ≤k<j} 2 L_k
/// sin φ_k φ̇_k) plus the κ = j + 1 entry. Friction: ∂²D/∂φ̇² E, i.e. s (δ_j on the diagonal,
/// −δ_{j+1} right of it) for relative friction with relative angles.
template <typename Scalar, int N>
void inverse_dynamics_derivatives(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                  RowView<Scalar> G, RowView<Scalar> H) {
  const int n = model.links();
  const typename Data<Scalar, N>::VectorV &beta = model.beta(), &L = model.length();
  typename Data<Scalar, N>::DerivativeTerms& t = data.terms;
  const typename Data<Scalar, N>::LinkProducts& p = data.products;
  const Scalar& s = model.sign();
  const bool absolute = model.uses_absolute_angles();
  link_products(model, data);
  for (int k = 1; k <= n; ++k) {
    const Scalar c = data.cos_phi(k), sn = data.sin_phi(k), w = data.phi_rate(k),
                 a = data.phi_acc(k);
    const Scalar P = c * a - sn * (w * w), R = sn * a + c * (w * w);
    const Scalar cw = Scalar(2) * c * w, sw = Scalar(2) * sn * w;
    t.length_p(k) = L(k) * P;
    t.length_r(k) = L(k) * R;
    t.beta_p(k) = beta(k) * P;
    t.beta_r(k) = beta(k) * R;
    t.length_cw(k) = L(k) * cw;
    t.length_sw(k) = L(k) * sw;
    t.beta_cw(k) = beta(k) * cw;
    t.beta_sw(k) = beta(k) * sw;
  }
  const Scalar xdd = data.phi_acc(0), g = model.gravity();
  const Scalar *LP = t.length_p.data(), *LR = t.length_r.data(), *LC = t.length_cw.data(),
               *LS = t.length_sw.data(), *BP = t.beta_p.data(), *BR = t.beta_r.data(),
               *BC = t.beta_cw.data(), *BS = t.beta_sw.data();
  if (absolute) {
    // Rows j ≥ 1: α_jk = β_j L_k for k < j, L_j β_k for k > j; the diagonal of G from the row
    // sums Σ_{k<j} (outward prefix sums) and Σ_{k>j} (inward suffix sums).
    Scalar sum_lp(0), sum_lr(0);
    for (int j = 1; j <= n; ++j) {
      Scalar *Gj = G.row(j), *Hj = H.row(j);
      const Scalar bs = s * p.beta_sin(j), bc = s * p.beta_cos(j), ls = s * p.length_sin(j),
                   lc = s * p.length_cos(j);
      Gj[0] = Hj[0] = Scalar(0);
      for (int k = 1; k < j; ++k) {
        Gj[k] = bs * LP[k] - bc * LR[k];
        Hj[k] = bs * LC[k] - bc * LS[k];
      }
      for (int k = j + 1; k <= n; ++k) {
        Gj[k] = ls * BP[k] - lc * BR[k];
        Hj[k] = ls * BC[k] - lc * BS[k];
      }
      Gj[j] = (-bs * xdd - g * bc) - (bs * sum_lp - bc * sum_lr);
      Hj[j] = Scalar(0);
      sum_lp += LP[j];
      sum_lr += LR[j];
    }
    Scalar sum_bp(0), sum_br(0);
    for (int j = n; j >= 1; --j) {
      G(j, j) -= s * (p.length_sin(j) * sum_bp - p.length_cos(j) * sum_br);
      sum_bp += BP[j];
      sum_br += BR[j];
    }
  } else {
    // Prefix sums Σ_{k<κ} of the L terms and suffix sums Σ_{k≥κ} of the β terms, in place.
    Scalar lp(0), lr(0), lcw(0), lsw(0), bp(0), br(0), bcw(0), bsw(0);
    for (int k = 1; k <= n; ++k) {
      const Scalar LPk = LP[k], LRk = LR[k], LCk = LC[k], LSk = LS[k];
      t.length_p(k) = lp;
      t.length_r(k) = lr;
      t.length_cw(k) = lcw;
      t.length_sw(k) = lsw;
      lp += LPk;
      lr += LRk;
      lcw += LCk;
      lsw += LSk;
    }
    for (int k = n; k >= 1; --k) {
      bp += BP[k];
      br += BR[k];
      bcw += BC[k];
      bsw += BS[k];
      t.beta_p(k) = bp;
      t.beta_r(k) = br;
      t.beta_cw(k) = bcw;
      t.beta_sw(k) = bsw;
    }
    for (int j = 1; j <= n; ++j) {
      Scalar *Gj = G.row(j), *Hj = H.row(j);
      const Scalar bs = s * p.beta_sin(j), bc = s * p.beta_cos(j), ls = s * p.length_sin(j),
                   lc = s * p.length_cos(j);
      Gj[0] = Hj[0] = Scalar(0);
      const Scalar gx = bs * xdd + g * bc;
      // Σ_{κ≤k<j} = prefix(j) − prefix(κ) for H, plus the k > j part (the κ = j + 1 entry).
      const Scalar hc = LC[j], hs = LS[j];
      const Scalar tail = j < n ? Scalar(ls * BC[j + 1] - lc * BS[j + 1]) : Scalar(0);
      for (int k = 1; k <= j; ++k) {
        Gj[k] = (bc * LR[k] - bs * LP[k]) - gx;
        Hj[k] = (bs * (hc - LC[k]) - bc * (hs - LS[k])) + tail;
      }
      for (int k = j + 1; k <= n; ++k) {
        Gj[k] = ls * BP[k] - lc * BR[k];
        Hj[k] = ls * BC[k] - lc * BS[k];
      }
    }
  }
  // Row 0: τ_0's derivatives, −β_k R_k and −2 β_k sin φ_k φ̇_k (their suffix sums for relative
  // angles), times s; H_00 = δ_0.
  G(0, 0) = Scalar(0);
  H(0, 0) = joint_friction_slope(model, data.phi_rate, 0);
  for (int k = 1; k <= n; ++k) {
    G(0, k) = -s * BR[k];
    H(0, k) = -s * BS[k];
  }
  for (int k = 0; k <= n && model.simplified(); ++k) G(0, k) = H(0, k) = Scalar(0);
  // ∂²D/∂φ̇² E with the law's slopes k_j = ∂Q_j/∂ω_j (friction.hpp): relative friction
  // ω_j = φ̇_j − φ̇_{j−1}, absolute ω_j = φ̇_j.
  const auto slope = [&](int j) { return joint_friction_slope(model, data.phi_rate, j); };
  for (int j = 1; j <= n; ++j) {
    if (model.absolute_friction()) {
      if (absolute)
        H(j, j) += s * slope(j);
      else
        for (int k = 1; k <= j; ++k) H(j, k) += s * slope(j);
    } else if (absolute) {
      H(j, j) += s * (j < n ? Scalar(slope(j) + slope(j + 1)) : Scalar(slope(j)));
      if (j < n) {
        H(j, j + 1) -= s * slope(j + 1);
        H(j + 1, j) -= s * slope(j + 1);
      }
    } else {
      H(j, j) += s * slope(j);
      if (j < n) H(j, j + 1) -= s * slope(j + 1);
    }
  }
}

/// The articulated-body factorization of M_φ at data.sin_phi/cos_phi into data.factor: the
/// inward pass of aba without velocities, gravity or forces (IA_i from the tip inward).
template <typename Scalar, int N>
void articulated_factor(const Model<Scalar, N>& model, Data<Scalar, N>& data) {
  const int n = model.links();
  const typename Data<Scalar, N>::VectorV& len = model.length();
  typename Data<Scalar, N>::ArticulatedFactor& f = data.factor;
  ArticulatedInertia<Scalar> IA =
      body_inertia(model, n, Scalar(data.cos_phi(n)), Scalar(data.sin_phi(n)));
  for (int i = n; i >= 1; --i) {
    const Scalar inv_d = Scalar(1) / IA.A00;
    const Scalar &cp = data.cos_phi(i - 1), &sp = data.sin_phi(i - 1), &Lp = len(i - 1);
    const Scalar ex = -Lp * cp, ey = Lp * sp;
    const Scalar g = IA.A01 * ex + IA.A02 * ey;
    f.inv_d(i) = inv_d;
    f.A01(i) = IA.A01;
    f.A02(i) = IA.A02;
    f.g(i) = g;
    f.w1(i) = IA.A01 * inv_d;
    f.w2(i) = IA.A02 * inv_d;
    f.ex(i) = ex;
    f.ey(i) = ey;
    articulated_inward_step(model, i, IA, inv_d, ex, ey, g, cp, sp);
  }
  f.cart_mass = IA.A11;
}

/// X ← scale · E⁻¹ M_φ⁻¹ X for `cols` columns at once, with data.factor: X has n + 1 rows of
/// `cols` contiguous entries (row i starts at X + i·stride). On entry rows 1..n hold forces
/// conjugate to φ and row 0 the cart force; on return the user accelerations (ẍ, θ̈) times
/// `scale`. With a known cart acceleration (known_xdd) row 0 holds that acceleration instead
/// and stays as it is (times scale): the links are solved on a moving base, A φ̈ = τ − b ẍ.
///   inward:  τ_i = Σ_{k≥i} X_k (the joint torque conjugate to ψ_i), ρ_i = (τ_i + Q_0)/d_i,
///            Q ← (e_i·Q_lin − τ_i − g_i ρ_i, Q_lin − (IA_01, IA_02)_i ρ_i);
///   cart:    ẍ = (X_0 − Q_1)/IA_0,11;
///   outward: a ← a − e_i φ̈_{i−1}, φ̈_i = ρ_i + (U_i/d_i)·a from a = (ẍ, 0); θ̈_i = s φ̈_i
///            (absolute angles) or s (φ̈_i − φ̈_{i−1}) (relative).
/// Q, τ and a use the rows of data.solve_rows (cols ≤ 2n + 3).
template <typename Scalar, int N>
void solve_mass_matrix(const Model<Scalar, N>& model, Data<Scalar, N>& data, Scalar* X,
                       Eigen::Index stride, int cols, bool known_xdd, const Scalar& scale) {
  const int n = model.links();
  const typename Data<Scalar, N>::ArticulatedFactor& f = data.factor;
  Scalar* IPEND_RESTRICT Q0 = &data.solve_rows(0, 0);
  Scalar* IPEND_RESTRICT Q1 = &data.solve_rows(1, 0);
  Scalar* IPEND_RESTRICT Q2 = &data.solve_rows(2, 0);
  Scalar* IPEND_RESTRICT T = &data.solve_rows(3, 0);
  for (int c = 0; c < cols; ++c) Q0[c] = Q1[c] = Q2[c] = T[c] = Scalar(0);
  for (int i = n; i >= 1; --i) {
    Scalar* IPEND_RESTRICT Xi = X + i * stride;
    const Scalar inv_d = f.inv_d(i), ex = f.ex(i), ey = f.ey(i), g = f.g(i), A01 = f.A01(i),
                 A02 = f.A02(i);
    for (int c = 0; c < cols; ++c) {
      const Scalar tau = T[c] + Xi[c];
      const Scalar rho = (tau + Q0[c]) * inv_d;
      T[c] = tau;
      Q0[c] = ((ex * Q1[c] + ey * Q2[c]) - tau) - g * rho;
      Q1[c] -= A01 * rho;
      Q2[c] -= A02 * rho;
      Xi[c] = rho;
    }
  }
  Scalar* IPEND_RESTRICT X0 = X;
  if (!known_xdd) {
    const Scalar inv_m = Scalar(1) / f.cart_mass;
    for (int c = 0; c < cols; ++c) X0[c] = (X0[c] - Q1[c]) * inv_m;
  }
  // a = (a1, a2) in rows 0 and 2, φ̈_{i−1} in row 3.
  Scalar* IPEND_RESTRICT a1 = Q0;
  Scalar* IPEND_RESTRICT a2 = Q2;
  Scalar* IPEND_RESTRICT r_prev = T;
  for (int c = 0; c < cols; ++c) {
    a1[c] = X0[c];
    a2[c] = Scalar(0);
    r_prev[c] = Scalar(0);
    X0[c] *= scale;
  }
  const Scalar out = scale * model.sign();
  const bool relative = !model.uses_absolute_angles();
  for (int i = 1; i <= n; ++i) {
    Scalar* IPEND_RESTRICT Xi = X + i * stride;
    const Scalar ex = f.ex(i), ey = f.ey(i), w1 = f.w1(i), w2 = f.w2(i);
    for (int c = 0; c < cols; ++c) {
      a1[c] -= ex * r_prev[c];
      a2[c] -= ey * r_prev[c];
      const Scalar r = Xi[c] + (w1 * a1[c] + w2 * a2[c]);
      Xi[c] = out * (relative ? Scalar(r - r_prev[c]) : r);
      r_prev[c] = r;
    }
  }
}

/// The checks of rnea_derivatives: q, v, qdd of nv finite entries each.
template <typename DQ, typename DV, typename DA>
void require_states(Eigen::Index nv, const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& v,
                    const Eigen::MatrixBase<DA>& qdd) {
  require_vector("q", q, nv);
  require_vector("v", v, nv);
  require_vector("qdd", qdd, nv);
}

}  // namespace detail

/// Derivatives of the inverse dynamics τ = ID(q, v, q̈) = M(q) q̈ + h(q, v) (friction included;
/// the simplified model's cart row is m ẍ): data.dtau_dq = ∂τ/∂q, data.dtau_dv = ∂τ/∂v, and
/// data.M = ∂τ/∂q̈ (mass_matrix). Analytic, O(n²) (see the top of this header), no allocation.
/// Throws InvalidArgument for wrong sizes or non-finite entries of q, v, qdd.
template <typename Scalar, int N, typename DQ, typename DV, typename DA>
void rnea_derivatives(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                      const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& v,
                      const Eigen::MatrixBase<DA>& qdd) {
  detail::require_states(model.nv(), q, v, qdd);
  mass_matrix(model, data, q);
  detail::to_link_rates(model, v, data.phi_rate);
  detail::to_link_rates(model, qdd, data.phi_acc);
  detail::inverse_dynamics_derivatives<Scalar, N>(
      model, data, {data.dtau_dq.data(), data.dtau_dq.outerStride()},
      {data.dtau_dv.data(), data.dtau_dv.outerStride()});
  detail::rows_to_user_forces(model, data.dtau_dq);
  detail::rows_to_user_forces(model, data.dtau_dv);
}

/// Derivatives of the forward dynamics q̈ = f(q, v, u) (u the cart force, or the cart
/// acceleration for `input: acceleration`; every model option): data.dqdd_dq = ∂q̈/∂q,
/// data.dqdd_dv = ∂q̈/∂v, data.dqdd_du = ∂q̈/∂u, and data.qdd = q̈ (forward_dynamics) itself.
/// Analytic, O(n²): −M⁻¹ of the inverse-dynamics derivatives at q̈, M⁻¹ applied by the
/// articulated-body factorization (see the top of this header); no allocation. The simplified
/// model gives the derivatives of the simplified equations (ẍ = F/m). Throws InvalidArgument for
/// wrong sizes or non-finite entries of q, v, u. Returns data.qdd.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& forward_dynamics_derivatives(
    const Model<Scalar, N>& model, Data<Scalar, N>& data, const Eigen::MatrixBase<DQ>& q,
    const Eigen::MatrixBase<DV>& v, const Scalar& u) {
  detail::require_arguments(model.nv(), q, v, u);
  const int n = model.links(), nv = n + 1;
  detail::forward_dynamics_unchecked(model, data, q, v, u);
  detail::link_directions(model, data, q);
  detail::to_link_rates(model, v, data.phi_rate);
  detail::to_link_rates(model, data.qdd, data.phi_acc);
  // One row-major block W = [G E | H E | −e_0 ∂ẍ/∂F] (n + 1) × (2n + 3), so that one solve covers
  // every column; then −E⁻¹ M_φ⁻¹ W is copied out.
  typename Data<Scalar, N>::DerivativeRows& W = data.derivative_rows;
  const Eigen::Index stride = W.outerStride();
  detail::inverse_dynamics_derivatives<Scalar, N>(model, data, {W.data(), stride},
                                                  {W.data() + nv, stride});
  const bool known_xdd = model.input() == Input::acceleration || model.simplified();
  W.col(2 * nv).setZero();
  if (known_xdd) {
    W.row(0).setZero();
    W(0, 2 * nv) =
        model.input() == Input::acceleration ? Scalar(-1) : Scalar(Scalar(-1) / model.total_mass());
  } else {
    W(0, 2 * nv) = Scalar(-1);
  }
  detail::articulated_factor(model, data);
  detail::solve_mass_matrix(model, data, W.data(), stride, 2 * nv + 1, known_xdd, Scalar(-1));
  data.dqdd_dq = W.leftCols(nv);
  data.dqdd_dv = W.middleCols(nv, nv);
  data.dqdd_du = W.col(2 * nv);
  return data.qdd;
}

}  // namespace ipend
