// SPDX-License-Identifier: MIT
#pragma once

#include "model.hpp"

namespace ipend {
namespace detail {

/// Joint forces of the canonical chain, τ_ψ = T⁻ᵀ Q − ∂D/∂ψ̇, into data.tau (Q = (F, 0, …, 0)
/// and T = blockdiag(1, T'), so T⁻ᵀ Q = Q): τ_0 = F − δ_0 ẋ; relative friction τ_i = −δ_i ψ̇_i;
/// absolute friction τ_i = −Σ_{k≥i} δ_k φ̇_k with φ̇_k = Σ_{j≤k} ψ̇_j. data.dpsi must hold ψ̇.
template <typename Scalar, int N>
void aba_joint_forces(const Model<Scalar, N>& model, Data<Scalar, N>& data, const Scalar& force) {
  const int n = model.links();
  const typename Data<Scalar, N>::VectorV& d = model.damping();
  data.tau(0) = force - d(0) * data.dpsi(0);
  if (!model.absolute_friction()) {
    for (int i = 1; i <= n; ++i) data.tau(i) = -d(i) * data.dpsi(i);
    return;
  }
  Scalar phidot(0);
  for (int i = 1; i <= n; ++i) {
    phidot += data.dpsi(i);
    data.tau(i) = d(i) * phidot;
  }
  Scalar suffix(0);
  for (int i = n; i >= 1; --i) {
    suffix += data.tau(i);
    data.tau(i) = -suffix;
  }
}

}  // namespace detail

/// Forward dynamics q̈ = M⁻¹(Q − h) in O(n) by the planar articulated-body algorithm
/// (Featherstone, RBDA Table 7.1) on 3-vectors [ω, vx, vy]; same contract as
/// forward_dynamics_crba (u = cart force F, or cart acceleration for `input: acceleration`;
/// data.force receives the cart force).
///
/// On the canonical chain (joint angles ψ, hinge axis S = [−1, 0, 0], cart S_0 = [0, 1, 0],
/// gravity as the base acceleration a_w = [0, 0, g]):
///  1. outward: v_i = X_i v_{i−1} + S ψ̇_i, c_i = v_i × S ψ̇_i, IA_i = I_i, pA_i = v_i ×* I_i v_i;
///  2. inward:  U_i = IA_i S, d_i = Sᵀ U_i, u_i = τ_i − Sᵀ pA_i,
///     IA_{i−1} += X_iᵀ (IA_i − U_i U_iᵀ / d_i) X_i, pA_{i−1} += X_iᵀ (pA_i + Ia_i c_i + U_i u_i / d_i);
///  3. outward: a_i = X_i a_{i−1} + c_i, ψ̈_i = (u_i − U_iᵀ a_i) / d_i, a_i += S ψ̈_i;
/// then q̈ = T⁻¹ ψ̈. Because S is a coordinate axis, IA_i − U_i U_iᵀ/d_i has a zero first row and
/// column, and X_iᵀ(·)X_i reduces to rotating a symmetric 2×2 block and shifting it by L_{i−1}.
/// When ẍ is known (acceleration input; simplified model ẍ = F / (m0 + Σm)), the cart is a moving
/// base with acceleration [0, ẍ, g] and the algorithm runs on the links only; the cart force is
/// then F = S_0ᵀ(IA_0 a_0 + pA_0) + δ_0 ẋ (simplified: (m0 + Σm) ẍ).
///
/// Scalars: double, float, long double, and autodiff scalars whose derivative vectors all have
/// the same size (fixed-size derivatives, or unseeded); forward_dynamics sends seeded
/// run-time-size autodiff to forward_dynamics_crba instead.
/// Workspace: data.f holds pass 1's pA_i, data.a c_i, data.v pass 3's coefficients,
/// data.tau τ_i, data.ddpsi ψ̈; IA_i lives in registers (a chain has one child per body). No allocation. Unlike forward_dynamics_crba it leaves data.M
/// and data.h untouched.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& aba(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                             const Eigen::MatrixBase<DQ>& q,
                                             const Eigen::MatrixBase<DV>& v, const Scalar& u) {
  detail::require_finite("u", u);
  joint_angles(model, data, q);
  detail::require_vector("v", v, model.nv());
  to_joint_rates(model, v, data.dpsi);
  const int n = model.links();
  const bool known_xdd = model.input() == Input::acceleration || model.simplified();
  detail::aba_joint_forces(model, data, known_xdd ? Scalar(0) : u);

  const typename Data<Scalar, N>::VectorV &mass = model.mass(), &first = model.first_moment(),
                                          &inertia = model.pivot_inertia(), &len = model.length();
  // Pass 1 (outward): velocities, velocity-product accelerations c_i (data.a), pA_i = v ×* I v
  // (data.f). IA_i starts as I_i and is formed in pass 2.
  Scalar w0(0), vx0 = data.dpsi(0), vy0(0);
  data.f.col(0).setZero();
  for (int i = 1; i <= n; ++i) {
    const Scalar &c = data.cos_psi(i), &s = data.sin_psi(i), &L = len(i - 1);
    const Scalar &m = mass(i), &h = first(i);
    const Scalar qd = data.dpsi(i);
    const Scalar t = vx0 - L * w0;
    const Scalar w = w0 - qd, vx = c * t - s * vy0, vy = s * t + c * vy0;
    data.a(1, i) = -qd * vy;
    data.a(2, i) = qd * vx;
    const Scalar p1 = m * vx - h * w, p2 = m * vy;
    data.f(0, i) = vx * p2 - vy * p1;
    data.f(1, i) = -w * p2;
    data.f(2, i) = w * p1;
    w0 = w;
    vx0 = vx;
    vy0 = vy;
  }
  // Pass 2 (inward): articulated inertia IA_i (upper triangle I00 … I22) and bias pA_i, carried
  // in registers: on a chain IA_{i−1} = I_{i−1} + X_iᵀ Ia_i X_i and pA_{i−1} = pA_{i−1} +
  // X_iᵀ pa_i. With w = (IA_01, IA_02), Ia's 2×2 block is K = [I11 I12; I12 I22] − w wᵀ/d, so
  // Rᵀ K R = Rᵀ[I11 I12; I12 I22]R − (Rᵀw)(Rᵀw)ᵀ/d keeps the division off the products.
  // Pass 3's ψ̈_i = (u_i − U_iᵀ a)/d_i is prepared as r0 + α t + γ a_2 (into data.v(·, i)).
  Scalar I00 = inertia(n), I01 = -first(n), I02(0), I11 = mass(n), I12(0), I22 = mass(n);
  Scalar f0 = data.f(0, n), f1 = data.f(1, n), f2 = data.f(2, n);
  for (int i = n; i >= 1; --i) {
    const Scalar &c = data.cos_psi(i), &s = data.sin_psi(i), &L = len(i - 1);
    const Scalar c1 = data.a(1, i), c2 = data.a(2, i);
    const Scalar inv_d = Scalar(1) / I00;
    const Scalar ui = data.tau(i) + f0;
    const Scalar r0 = (ui + I01 * c1 + I02 * c2) * inv_d;
    const Scalar alpha = c * I01 + s * I02, gamma = c * I02 - s * I01;
    const Scalar alpha_d = alpha * inv_d, gamma_d = gamma * inv_d;
    data.v(0, i) = r0;
    data.v(1, i) = alpha_d;
    data.v(2, i) = gamma_d;
    // pa = pA + Ia c + U u/d.
    const Scalar pa0 = f0 - ui;
    const Scalar pa1 = f1 + I11 * c1 + I12 * c2 - I01 * r0;
    const Scalar pa2 = f2 + I12 * c1 + I22 * c2 - I02 * r0;
    const Scalar cc = c * c, ss = s * s, cs = c * s;
    const Scalar K00 = cc * I11 + Scalar(2) * cs * I12 + ss * I22 - alpha * alpha_d;
    const Scalar K01 = cs * (I22 - I11) + (cc - ss) * I12 - alpha * gamma_d;
    const Scalar K11 = ss * I11 - Scalar(2) * cs * I12 + cc * I22 - gamma * gamma_d;
    // IA_{i−1} = I_{i−1} + Xᵀ Ia X: shift of the rotated block by the parent's length L.
    const Scalar &mp = mass(i - 1), &hp = first(i - 1);
    I00 = inertia(i - 1) + L * L * K00;
    I01 = -hp - L * K00;
    I02 = -L * K01;
    I11 = mp + K00;
    I12 = K01;
    I22 = mp + K11;
    // pA_{i−1} += Xᵀ pa.
    const Scalar fx = c * pa1 + s * pa2;
    f0 = data.f(0, i - 1) + pa0 - L * fx;
    f1 = data.f(1, i - 1) + fx;
    f2 = data.f(2, i - 1) + c * pa2 - s * pa1;
  }
  // Cart: free joint along x (force input) or a base of known acceleration; (I11, I12, f1) are
  // now IA_0(1, 1), IA_0(1, 2), pA_0(1).
  const Scalar& g = model.gravity();
  Scalar xdd;
  if (model.input() == Input::acceleration) {
    xdd = u;
  } else if (model.simplified()) {
    xdd = u / model.total_mass();
  } else {
    xdd = (data.tau(0) - f1 - I12 * g) / I11;
  }
  data.ddpsi(0) = xdd;
  // Pass 3 (outward): a_i = X_i a_{i−1} + c_i, ψ̈_i = a_{i−1,0} + r with
  // r = (u_i − U_iᵀ a_i)/d_i − a_{i−1,0} = r0 + α t + γ a_2 (t = a_1 − L a_0), a_{i,0} = −r.
  Scalar a0(0), a1 = xdd, a2 = g;
  for (int i = 1; i <= n; ++i) {
    const Scalar &c = data.cos_psi(i), &s = data.sin_psi(i), &L = len(i - 1);
    const Scalar t = a1 - L * a0;
    const Scalar r = data.v(0, i) + data.v(1, i) * t + data.v(2, i) * a2;
    const Scalar b1 = c * t - s * a2 + data.a(1, i), b2 = s * t + c * a2 + data.a(2, i);
    data.ddpsi(i) = a0 + r;
    a0 = -r;
    a1 = b1;
    a2 = b2;
  }
  data.qdd = data.ddpsi;
  from_joint_rates(model, data.qdd);
  if (model.input() == Input::force)
    data.force = u;
  else if (model.simplified())
    data.force = model.total_mass() * xdd;
  else
    data.force = I11 * xdd + I12 * g + f1 + model.damping()(0) * data.dpsi(0);
  return data.qdd;
}

}  // namespace ipend
