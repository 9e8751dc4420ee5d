// SPDX-License-Identifier: MIT
#pragma once

#include <string>

#include "ipend/algorithm/aba.hpp"
#include "ipend/core/trig.hpp"

namespace ipend {

/// Links up to which closed_form_dynamics applies (and forward_dynamics uses it).
inline constexpr int closed_form_max_links = 2;

namespace detail {

/// The numbers closed_form_values reads, taken from one model: `const ModelScalar&` each, so a
/// Lanes<W> state applies the same constants to every lane (each operation broadcasts them).
template <typename ModelScalar, int N>
struct ModelConstants {
  const Model<ModelScalar, N>& model;
  IPEND_ALWAYS_INLINE const ModelScalar& inv_m() const {
    return model.closed_form_constants().inv_m;
  }
  IPEND_ALWAYS_INLINE const ModelScalar& sb(int j) const {
    return model.closed_form_constants().sb[j];
  }
  IPEND_ALWAYS_INLINE const ModelScalar& gb(int j) const {
    return model.closed_form_constants().gb[j];
  }
  IPEND_ALWAYS_INLINE const ModelScalar& cb(int j) const {
    return model.closed_form_constants().cb[j];
  }
  IPEND_ALWAYS_INLINE const ModelScalar& a12() const { return model.closed_form_constants().a12; }
  IPEND_ALWAYS_INLINE const ModelScalar& alpha(int j) const { return model.alpha()(j); }
  IPEND_ALWAYS_INLINE const ModelScalar& total_mass() const { return model.total_mass(); }
  /// Q_j(rate), model/friction.hpp's friction_force.
  template <typename Rate>
  IPEND_ALWAYS_INLINE Rate friction(int j, const Rate& rate) const {
    return friction_force(model, j, rate);
  }
  /// The flags that choose code paths.
  IPEND_ALWAYS_INLINE int quarter() const { return model.closed_form_constants().quarter; }
  IPEND_ALWAYS_INLINE bool absolute() const { return model.uses_absolute_angles(); }
  IPEND_ALWAYS_INLINE bool absolute_friction() const { return model.absolute_friction(); }
  IPEND_ALWAYS_INLINE Input input() const { return model.input(); }
  IPEND_ALWAYS_INLINE bool simplified() const { return model.simplified(); }
};

/// Where closed_form_constant_values puts each constant the closed form reads (and LaneConstants
/// finds it): kSb + j − 1 for link j = 1, 2 (likewise kGb, kCb, kAlpha), kDamping + j and
/// kCoulomb + j for joint j = 0, 1, 2.
enum ClosedFormConstant : int {
  kInvM = 0,
  kSb = 1,
  kGb = 3,
  kCb = 5,
  kA12 = 7,
  kAlpha = 8,
  kTotalMass = 10,
  kDamping = 11,
  kCoulomb = 14,
  kCoulombVelocity = 17,
  kClosedFormCount = 18
};

/// out[k] = the model's constant k (ClosedFormConstant) as ModelConstants reads it; 0 for the
/// entries of links the model does not have. For models of n ≤ 2 links.
template <int N>
void closed_form_constant_values(const Model<double, N>& model, double (&out)[kClosedFormCount]) {
  const ModelConstants<double, N> K{model};
  const int n = model.links();
  for (double& x : out) x = 0.0;
  out[kInvM] = K.inv_m();
  out[kA12] = K.a12();
  out[kTotalMass] = K.total_mass();
  out[kCoulombVelocity] = model.coulomb_velocity();
  out[kDamping] = model.damping()(0);
  out[kCoulomb] = model.coulomb()(0);
  for (int j = 1; j <= n && j <= 2; ++j) {
    out[kSb + j - 1] = K.sb(j);
    out[kGb + j - 1] = K.gb(j);
    out[kCb + j - 1] = K.cb(j);
    out[kAlpha + j - 1] = K.alpha(j);
    out[kDamping + j] = model.damping()(j);
    out[kCoulomb + j] = model.coulomb()(j);
  }
}

#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
/// The numbers closed_form_values reads, one model per lane (Lanes<W> values: lane l holds lane
/// l's model's constant, so that lane computes exactly what ModelConstants of its own model
/// computes on a double), and the flags that choose code paths, which the W models must share
/// (integration/batch.hpp's RowModels checks that). Constant k (ClosedFormConstant) is c[k].
template <int W>
struct LaneConstants {
  using Lane = Lanes<W>;
  Lane c[kClosedFormCount];
  int quarter_ = 0;
  bool absolute_ = false, absolute_friction_ = false, coulomb_ = false, simplified_ = false;
  Input input_ = Input::force;

  IPEND_ALWAYS_INLINE const Lane& inv_m() const { return c[kInvM]; }
  IPEND_ALWAYS_INLINE const Lane& sb(int j) const { return c[kSb + j - 1]; }
  IPEND_ALWAYS_INLINE const Lane& gb(int j) const { return c[kGb + j - 1]; }
  IPEND_ALWAYS_INLINE const Lane& cb(int j) const { return c[kCb + j - 1]; }
  IPEND_ALWAYS_INLINE const Lane& a12() const { return c[kA12]; }
  IPEND_ALWAYS_INLINE const Lane& alpha(int j) const { return c[kAlpha + j - 1]; }
  IPEND_ALWAYS_INLINE const Lane& total_mass() const { return c[kTotalMass]; }
  /// Q_j(rate) by friction_law with each lane's δ_j, c_j and v_c.
  template <typename Rate>
  IPEND_ALWAYS_INLINE Rate friction(int j, const Rate& rate) const {
    return friction_law(coulomb_, c[kDamping + j], c[kCoulomb + j], c[kCoulombVelocity], rate);
  }
  IPEND_ALWAYS_INLINE int quarter() const { return quarter_; }
  IPEND_ALWAYS_INLINE bool absolute() const { return absolute_; }
  IPEND_ALWAYS_INLINE bool absolute_friction() const { return absolute_friction_; }
  IPEND_ALWAYS_INLINE Input input() const { return input_; }
  IPEND_ALWAYS_INLINE bool simplified() const { return simplified_; }
};
#endif

/// The closed form for n = L links (L = 1 or 2, a compile-time constant) on values of type
/// Scalar: the model's scalar, or Lanes<W> of W states at once. P gives the constants:
/// ModelConstants (one model for every lane) or LaneConstants (one model per lane). q(i), v(i)
/// read the state, qdd(i) receives q̈ and `force` the cart force. Returns sin_cos_n's verdict:
/// true for scalars; for Lanes, the mask of lanes whose sin/cos arguments were in the kernel's
/// range (the others' results are meaningless).
template <int L, typename Scalar, typename P, typename Q, typename V, typename Out>
IPEND_ALWAYS_INLINE auto closed_form_with(const P& K, const Q& q, const V& v, const Scalar& u,
                                          Out& qdd, Scalar& force) {
  static_assert(L == 1 || L == 2, "closed_form_values covers 1 or 2 links");
  constexpr int n = L;
  const bool absolute = K.absolute();
  const Input input = K.input();
  const bool known_xdd = input == Input::acceleration || K.simplified();
  // Raw angles a_j and rates ȧ_j: a_1 = θ_1, a_2 = θ_2 (absolute) or θ_1 + θ_2 (relative).
  const Scalar a[2] = {Scalar(q(1)), n == 1 || absolute ? Scalar(q(n)) : Scalar(q(1) + q(2))};
  const Scalar w1 = v(1), w2 = n == 1 || absolute ? Scalar(v(n)) : Scalar(v(1) + v(2));
  Scalar S[2], C[2];
  const auto in_range = detail::sin_cos_n(a, n, K.quarter(), S, C);
  const Scalar w1sq = w1 * w1, w2sq = w2 * w2;
  const Scalar damping_force = K.friction(0, Scalar(v(0)));
  // r0 = u − δ_0 ẋ − h_x, r_j = (s Q − s h)_j.
  Scalar b1 = K.sb(1) * C[0], b2(0), hx = -(K.sb(1) * S[0]) * w1sq, r1 = K.gb(1) * S[0], r2(0);
  // The link rows after eliminating ẍ: A ä = ρ with A = M_aa − b bᵀ/m (M_aa for known ẍ);
  // A12, A22 and everything of link 2 only exist for n = 2.
  Scalar A11 = K.alpha(1), A12(0), A22(0);
  if constexpr (n == 1) {
    r1 -= K.friction(1, w1);
  } else {
    // cos and sin of a_1 − a_2 (φ_1 − φ_2 = s (a_1 − a_2)); the quarter turn cancels.
    const Scalar Cd = C[0] * C[1] + S[0] * S[1], Sd = S[0] * C[1] - C[0] * S[1];
    b2 = K.sb(2) * C[1];
    hx -= (K.sb(2) * S[1]) * w2sq;
    const Scalar es = K.a12() * Sd;
    r1 -= es * w2sq;
    r2 = K.gb(2) * S[1] + es * w1sq;
    if (K.absolute_friction()) {
      r1 -= K.friction(1, w1);
      r2 -= K.friction(2, w2);
    } else {
      const Scalar f2 = K.friction(2, Scalar(w2 - w1));
      r1 += f2 - K.friction(1, w1);
      r2 -= f2;
    }
    A12 = K.a12() * Cd;
    A22 = K.alpha(2);
  }
  // cb_j = b_j / m; ρ = r − b ẍ (known ẍ) or r − (b/m) r0.
  Scalar rho1, rho2(0), r0(0), xdd(0), cb1(0), cb2(0);
  if (known_xdd) {
    xdd = input == Input::acceleration ? u : Scalar(u * K.inv_m());
    rho1 = r1 - b1 * xdd;
    if constexpr (n == 2) rho2 = r2 - b2 * xdd;
  } else {
    r0 = (u - damping_force) - hx;
    cb1 = K.cb(1) * C[0];
    A11 -= cb1 * b1;
    rho1 = r1 - cb1 * r0;
    if constexpr (n == 2) {
      cb2 = K.cb(2) * C[1];
      A12 -= cb1 * b2;
      A22 -= cb2 * b2;
      rho2 = r2 - cb2 * r0;
    }
  }
  // ä = adj(A) ρ / det A (n = 1: ä_1 = ρ_1 / A_11): one division.
  Scalar det = A11, n1 = rho1, n2(0);
  if constexpr (n == 2) {
    det = A11 * A22 - A12 * A12;
    n1 = A22 * rho1 - A12 * rho2;
    n2 = A11 * rho2 - A12 * rho1;
  }
  const Scalar inv_det = Scalar(1) / det;
  // ẍ = (r0 − b·ä)/m = ((r0/m) det − (b/m)·n)/det.
  if (!known_xdd) {
    Scalar cbn = cb1 * n1;
    if constexpr (n == 2) cbn += cb2 * n2;
    xdd = ((K.inv_m() * r0) * det - cbn) * inv_det;
  }
  const Scalar add1 = n1 * inv_det;
  Scalar b_add = b1 * add1;  // b·ä
  qdd(0) = xdd;
  qdd(1) = add1;
  if constexpr (n == 2) {
    const Scalar add2 = n2 * inv_det;
    qdd(2) = absolute ? add2 : Scalar((n2 - n1) * inv_det);
    b_add += b2 * add2;
  }
  if (input == Input::force)
    force = u;
  else if (K.simplified())
    force = K.total_mass() * xdd;
  else
    force = ((K.total_mass() * xdd + b_add) + hx) + damping_force;
  return in_range;
}

/// closed_form_with on one model's constants (every lane of a Lanes Scalar the same model).
template <int L, typename Scalar, typename ModelScalar, int N, typename Q, typename V, typename Out>
IPEND_ALWAYS_INLINE auto closed_form_values(const Model<ModelScalar, N>& model, const Q& q,
                                            const V& v, const Scalar& u, Out& qdd, Scalar& force) {
  return closed_form_with<L>(ModelConstants<ModelScalar, N>{model}, q, v, u, qdd, force);
}

/// closed_form_unchecked for n = L links, L a compile-time constant (1 or 2).
template <int L, typename Scalar, int N, typename DQ, typename DV>
IPEND_ALWAYS_INLINE const typename Data<Scalar, N>::VectorV& closed_form_links(
    const Model<Scalar, N>& model, Data<Scalar, N>& data, const Eigen::MatrixBase<DQ>& q,
    const Eigen::MatrixBase<DV>& v, const Scalar& u) {
  closed_form_values<L>(model, q, v, u, data.qdd, data.force);
  return data.qdd;
}

/// closed_form_dynamics without its argument checks: for callers that have checked n ≤ 2, the
/// sizes and finiteness of q and v, and u (the simulation's right-hand side checks z and u).
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& closed_form_unchecked(const Model<Scalar, N>& model,
                                                               Data<Scalar, N>& data,
                                                               const Eigen::MatrixBase<DQ>& q,
                                                               const Eigen::MatrixBase<DV>& v,
                                                               const Scalar& u) {
  if constexpr (N == 1 || N == 2) {
    return closed_form_links<N>(model, data, q, v, u);
  } else {
    if (model.links() == 1) return closed_form_links<1>(model, data, q, v, u);
    return closed_form_links<2>(model, data, q, v, u);
  }
}

}  // namespace detail

/// Forward dynamics for a cart with n ≤ 2 links from the Lagrangian written out in absolute
/// angles φ_j (clockwise from up, docs/MODEL.md §2 mapped to the top reference):
///   T = ½ m ẋ² + Σ_j β_j cos φ_j ẋ φ̇_j + ½ Σ_jk α_jk cos(φ_j − φ_k) φ̇_j φ̇_k,
///   V = g Σ_j β_j cos φ_j,   (m = m0 + Σ m_i, β and α_jj = α_j of Model::beta/alpha,
///   α_jk = L_j β_k for j < k),
/// so M = [m, β_j cos φ_j; β_j cos φ_j, α_jk cos(φ_j − φ_k)],
///    h_x = −Σ_j β_j sin φ_j φ̇_j², h_j = Σ_k α_jk sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j,
/// friction Q_j = −δ_j ψ̇_j + δ_{j+1} ψ̇_{j+1} (relative, ψ̇_j = φ̇_j − φ̇_{j−1}) or −δ_j φ̇_j
/// (absolute). It is solved in the raw angles a_j with φ_j = s a_j + φ_ref (a_1 = θ_1; a_2 = θ_2
/// for absolute, θ_1 + θ_2 for relative angles; s = ±1 the direction): multiplying the link rows
/// by s leaves s only in the cart coupling s β_j cos φ_j and in h_x, so the frame costs nothing
/// on the way from q to q̈. ẍ is eliminated first (Schur complement: A = M_aa − b bᵀ/m, 2×2 or
/// 1×1) and A ä = ρ solved by its adjugate: one division. Same contract as forward_dynamics_crba
/// (u = cart force or cart acceleration; data.force = the cart force). For these n it needs a
/// fraction of the instructions of aba; tests/test_closed_form.cpp checks it against aba and
/// CRBA + Cholesky for every model option. Throws for n > 2.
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
  detail::require_arguments(model.nv(), q, v, u);
  return detail::closed_form_unchecked(model, data, q, v, u);
}

}  // namespace ipend
