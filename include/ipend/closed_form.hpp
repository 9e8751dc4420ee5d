// SPDX-License-Identifier: MIT
#pragma once

#include <string>

#include "aba.hpp"

namespace ipend {

/// Links up to which closed_form_dynamics applies (and forward_dynamics uses it).
inline constexpr int closed_form_max_links = 2;

/// Forward dynamics for a cart with n ≤ 2 links from the Lagrangian written out in absolute
/// angles φ_j (clockwise from up, MODEL.md §2 mapped to the top reference):
///   T = ½ m ẋ² + Σ_j β_j cos φ_j ẋ φ̇_j + ½ Σ_jk α_jk cos(φ_j − φ_k) φ̇_j φ̇_k,
///   V = g Σ_j β_j cos φ_j,   (m = m0 + Σ m_i, β and α_jj = α_j of Model::beta/alpha,
///   α_jk = L_j β_k for j < k),
/// so M = [m, β_j cos φ_j; β_j cos φ_j, α_jk cos(φ_j − φ_k)],
///    h_x = −Σ_j β_j sin φ_j φ̇_j², h_j = Σ_k α_jk sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j,
/// friction Q_j = −δ_j ψ̇_j + δ_{j+1} ψ̇_{j+1} (relative, ψ̇_j = φ̇_j − φ̇_{j−1}) or −δ_j φ̇_j
/// (absolute), and M q̈_φ = Q − h is solved by the adjugate: one division. Same contract as
/// forward_dynamics_crba (u = cart force or cart acceleration; data.force = the cart force).
/// For these n it needs a quarter of the instructions of aba; tests/test_closed_form.cpp checks it
/// against aba and CRBA + Cholesky for every model option. Throws for n > 2.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& closed_form_dynamics(const Model<Scalar, N>& model,
                                                              Data<Scalar, N>& data,
                                                              const Eigen::MatrixBase<DQ>& q,
                                                              const Eigen::MatrixBase<DV>& v,
                                                              const Scalar& u) {
  const int n = model.links();
  if (n > closed_form_max_links)
    detail::fail("links", "closed_form_dynamics covers at most " +
                              std::to_string(closed_form_max_links) + " links, got " +
                              std::to_string(n));
  detail::require_finite("u", u);
  detail::require_vector("q", q, model.nv());
  detail::require_vector("v", v, model.nv());
  const Scalar& sgn = model.sign();
  const bool absolute = model.absolute_angles();
  // φ_j − φ_ref and φ̇_j.
  Scalar angle[2] = {sgn * q(1), Scalar(0)}, rate[2] = {sgn * v(1), Scalar(0)};
  Scalar s[2] = {Scalar(0), Scalar(0)}, c[2] = {Scalar(1), Scalar(1)};
  if (n == 2) {
    if (absolute) {
      angle[1] = sgn * q(2);
      rate[1] = sgn * v(2);
    } else {
      const Scalar sum = q(1) + q(2);
      angle[1] = sgn * sum;
      rate[1] = rate[0] + sgn * v(2);
    }
  }
  detail::sin_cos_n(angle, n, model.quarter(), s, c);

  const typename Data<Scalar, N>::VectorV &beta = model.beta(), &alpha = model.alpha(),
                                          &damping = model.damping();
  const Scalar& g = model.gravity();
  const Scalar& m = model.total_mass();
  const bool known_xdd = model.input() == Input::acceleration || model.simplified();
  Scalar xdd, p1, p2(0), b1, b2(0), hx;
  const Scalar damping_force = damping(0) * v(0);
  const Scalar w1 = rate[0], w1sq = w1 * w1;
  if (n == 1) {
    // M = [m b1; b1 a], r = Q − h.
    b1 = beta(1) * c[0];
    const Scalar bs = beta(1) * s[0];
    hx = -(bs * w1sq);
    const Scalar r1 = g * bs - damping(1) * w1;
    const Scalar& a = alpha(1);
    if (known_xdd) {
      xdd = model.input() == Input::acceleration ? u : Scalar(u / m);
      p1 = (r1 - b1 * xdd) / a;
    } else {
      const Scalar r0 = (u - damping_force) - hx;
      const Scalar inv_det = Scalar(1) / (m * a - b1 * b1);
      xdd = (a * r0 - b1 * r1) * inv_det;
      p1 = (m * r1 - b1 * r0) * inv_det;
    }
  } else {
    // M = [m b1 b2; b1 a1 e; b2 e a2], e = α_12 cos(φ1 − φ2), r = Q − h.
    const Scalar w2 = rate[1], w2sq = w2 * w2;
    const Scalar c12 = c[0] * c[1] + s[0] * s[1], s12 = s[0] * c[1] - c[0] * s[1];
    const Scalar a12 = model.length()(1) * beta(2);
    b1 = beta(1) * c[0];
    b2 = beta(2) * c[1];
    const Scalar bs1 = beta(1) * s[0], bs2 = beta(2) * s[1];
    const Scalar e = a12 * c12, es = a12 * s12;
    const Scalar &a1 = alpha(1), &a2 = alpha(2);
    hx = -(bs1 * w1sq + bs2 * w2sq);
    Scalar Q1, Q2;
    if (model.absolute_friction()) {
      Q1 = -damping(1) * w1;
      Q2 = -damping(2) * w2;
    } else {
      const Scalar f2 = damping(2) * (w2 - w1);
      Q1 = f2 - damping(1) * w1;
      Q2 = -f2;
    }
    const Scalar r1 = (Q1 + g * bs1) - es * w2sq, r2 = (Q2 + g * bs2) + es * w1sq;
    if (known_xdd) {
      xdd = model.input() == Input::acceleration ? u : Scalar(u / m);
      const Scalar t1 = r1 - b1 * xdd, t2 = r2 - b2 * xdd;
      const Scalar inv_det = Scalar(1) / (a1 * a2 - e * e);
      p1 = (a2 * t1 - e * t2) * inv_det;
      p2 = (a1 * t2 - e * t1) * inv_det;
    } else {
      const Scalar r0 = (u - damping_force) - hx;
      // Adjugate of the symmetric M: cofactors C_ij.
      const Scalar C00 = a1 * a2 - e * e, C01 = b2 * e - b1 * a2, C02 = b1 * e - b2 * a1;
      const Scalar C11 = m * a2 - b2 * b2, C12 = b1 * b2 - m * e, C22 = m * a1 - b1 * b1;
      // det M = (m a1 − b1²) a2 − b2² a1 + e (2 b1 b2 − m e): e, the last factor known, enters
      // once.
      const Scalar inv_det =
          Scalar(1) / ((C22 * a2 - b2 * b2 * a1) + e * (Scalar(2) * b1 * b2 - m * e));
      xdd = ((C00 * r0 + C01 * r1) + C02 * r2) * inv_det;
      p1 = ((C01 * r0 + C11 * r1) + C12 * r2) * inv_det;
      p2 = ((C02 * r0 + C12 * r1) + C22 * r2) * inv_det;
    }
  }
  data.qdd(0) = xdd;
  data.qdd(1) = sgn * p1;
  if (n == 2) {
    if (absolute)
      data.qdd(2) = sgn * p2;
    else
      data.qdd(2) = sgn * (p2 - p1);
  }
  if (model.input() == Input::force)
    data.force = u;
  else if (model.simplified())
    data.force = m * xdd;
  else
    data.force = ((m * xdd + b1 * p1) + b2 * p2) + hx + damping_force;
  return data.qdd;
}

}  // namespace ipend
