// SPDX-License-Identifier: MIT
#pragma once

#include "ipend/algorithm/articulated.hpp"
#include "ipend/core/trig.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/model/model.hpp"

namespace ipend {
namespace detail {

/// aba without its argument checks: for callers that have checked the sizes and finiteness of q
/// and v, and u (the simulation's right-hand side checks z and u).
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& aba_unchecked(const Model<Scalar, N>& model,
                                                       Data<Scalar, N>& data,
                                                       const Eigen::MatrixBase<DQ>& q,
                                                       const Eigen::MatrixBase<DV>& v,
                                                       const Scalar& u) {
  const int n = N == Eigen::Dynamic ? model.links() : N;
  const bool absolute = model.uses_absolute_angles();
  const Scalar& sgn = model.sign();
  const typename Data<Scalar, N>::VectorV &mass = model.mass(), &first = model.first_moment(),
                                          &len = model.length();

  link_directions(model, data, q);

  // Pass 1 (outward): rates, velocity products c_i (data.a rows 0–1, ω_i in row 2) and
  // pA_i = v ×* I v (data.f). (vx, vy) is the pivot's velocity, e the shift to the next pivot.
  Scalar phidot(0), w(0), vx = v(0), vy(0), ex(0), ey(0);
  data.dpsi(0) = v(0);
  for (int i = 1; i <= n; ++i) {
    Scalar psidot;
    if (absolute) {
      const Scalar rate = sgn * v(i);
      psidot = rate - phidot;
      phidot = rate;
    } else {
      psidot = sgn * v(i);
      phidot += psidot;
    }
    const Scalar &sp = data.sin_phi(i), &cp = data.cos_phi(i);
    data.dpsi(i) = psidot;
    vx += w * ex;
    vy += w * ey;
    w = -phidot;
    const Scalar &m = mass(i), &h = first(i);
    const Scalar ha = -h * cp, hb = h * sp;
    data.a(0, i) = -psidot * vy;
    data.a(1, i) = psidot * vx;
    data.a(2, i) = w;
    const Scalar f1 = ha * w + m * vx, f2 = hb * w + m * vy;
    data.f(0, i) = w * (hb * vx - ha * vy);
    data.f(1, i) = -w * f2;
    data.f(2, i) = w * f1;
    ex = -len(i) * cp;
    ey = len(i) * sp;
  }

  // Pass 2 (inward): IA_i (A..) and pA_i (Q.) of the body at hand, carried in registers. The
  // parent's values are formed as (its own terms + what needs no 1/d) − (product)·(1/d), so the
  // division is the only long step of the recursion. Pass 3's u/d and w/d go to data.v.
  data.f.col(0).setZero();
  detail::ArticulatedInertia<Scalar> IA =
      body_inertia(model, n, Scalar(data.cos_phi(n)), Scalar(data.sin_phi(n)));
  Scalar Q0 = data.f(0, n), Q1 = data.f(1, n), Q2 = data.f(2, n), suffix(0);
  const bool absolute_friction = model.absolute_friction();
  for (int i = n; i >= 1; --i) {
    Scalar tau;
    if (absolute_friction) {
      suffix += friction_force(model, i, Scalar(-data.a(2, i)));  // ω_i = φ̇_i = −w
      tau = -suffix;
    } else {
      tau = -friction_force(model, i, Scalar(data.dpsi(i)));
    }
    const Scalar inv_d = Scalar(1) / IA.A00;
    const Scalar &c1 = data.a(0, i), &c2 = data.a(1, i);
    const Scalar &cp = data.cos_phi(i - 1), &sp = data.sin_phi(i - 1), &L = len(i - 1);
    const Scalar ex = -L * cp, ey = L * sp;
    const Scalar wc = IA.A01 * c1 + IA.A02 * c2;
    const Scalar rho = ((tau + wc) + Q0) * inv_d;
    data.v(0, i) = (tau + Q0) * inv_d;
    data.v(1, i) = IA.A01 * inv_d;
    data.v(2, i) = IA.A02 * inv_d;
    const Scalar g = IA.A01 * ex + IA.A02 * ey;
    const Scalar b1 = Q1 + (IA.A11 * c1 + IA.A12 * c2), b2 = Q2 + (IA.A12 * c1 + IA.A22 * c2);
    Q0 = (data.f(0, i - 1) + ((ex * b1 + ey * b2) - tau)) - g * rho;
    Q1 = (data.f(1, i - 1) + b1) - IA.A01 * rho;
    Q2 = (data.f(2, i - 1) + b2) - IA.A02 * rho;
    articulated_inward_step(model, i, IA, inv_d, ex, ey, g, cp, sp);
  }

  // Cart: free joint along x (force input) or a base of known acceleration; (IA.A11, IA.A12, Q1) are
  // now IA_0(1, 1), IA_0(1, 2), pA_0(1) (the cart's own terms: diag(0, m0, m0), no pA).
  const Scalar& g = model.gravity();
  const Scalar damping_force = friction_force(model, 0, Scalar(v(0)));
  Scalar xdd;
  if (model.input() == Input::acceleration) {
    xdd = u;
  } else if (model.simplified()) {
    xdd = u / model.total_mass();
  } else {
    xdd = ((u - damping_force) - Q1 - IA.A12 * g) / IA.A11;
  }

  // Pass 3 (outward): r_i = φ̈_i from the parent's acceleration (ω̇ = −r_{i−1}, linear a1, a2).
  Scalar r_prev(0), a1 = xdd, a2 = g;
  for (int i = 1; i <= n; ++i) {
    const Scalar ex_i = -len(i - 1) * data.cos_phi(i - 1), ey_i = len(i - 1) * data.sin_phi(i - 1);
    const Scalar &beta1 = data.v(1, i), &beta2 = data.v(2, i);
    const Scalar t1 = a1 + data.a(0, i), t2 = a2 + data.a(1, i);
    const Scalar r =
        (data.v(0, i) + beta1 * t1 + beta2 * t2) - (beta1 * ex_i + beta2 * ey_i) * r_prev;
    a1 = t1 - ex_i * r_prev;
    a2 = t2 - ey_i * r_prev;
    if (absolute)
      data.qdd(i) = sgn * r;
    else
      data.qdd(i) = sgn * (r - r_prev);
    r_prev = r;
  }
  data.qdd(0) = xdd;
  if (model.input() == Input::force)
    data.force = u;
  else if (model.simplified())
    data.force = model.total_mass() * xdd;
  else
    data.force = IA.A11 * xdd + IA.A12 * g + Q1 + damping_force;
  return data.qdd;
}

}  // namespace detail

/// Forward dynamics q̈ = M⁻¹(Q − h) in O(n) by the planar articulated-body algorithm
/// (Featherstone, RBDA Table 7.1) on 3-vectors [ω, vx, vy]; same contract as
/// forward_dynamics_crba (u = cart force F, or cart acceleration for `input: acceleration`;
/// data.force receives the cart force).
///
/// Coordinates: body i's quantities are expressed at its pivot O_i in world-aligned axes, so
/// every joint transform is a pure shift: O_i = O_{i−1} + L_{i−1} (sin φ_{i−1}, cos φ_{i−1}),
/// X_i = [1 0 0; e_x 1 0; e_y 0 1] with e = L_{i−1} (−cos φ_{i−1}, sin φ_{i−1}), and the hinge
/// axis is S = [−1, 0, 0] at every pivot (the cart: S_0 = [0, 1, 0]). φ_i is link i's absolute
/// clockwise angle from up (docs/MODEL.md §2 mapped to the top reference), so only the first-moment
/// terms of the body inertia turn with the link: I_i = [Io h_a h_b; h_a m 0; h_b 0 m],
/// (h_a, h_b) = h (−cos φ_i, sin φ_i). Gravity is the base acceleration a_0 = [0, ẍ, g].
///  1. outward: ω_i = −φ̇_i, pivot velocity v_i = v_{i−1} + ω_{i−1} e, c_i = v_i × S ψ̇_i =
///     [0, −ψ̇_i v_y, ψ̇_i v_x], pA_i = v_i ×* I_i v_i;
///  2. inward:  d_i = IA_00, u_i = τ_i + pA_0 (U = IA S = −IA col 0), ρ_i = (u_i + w·c_i)/d_i with
///     w = (IA_01, IA_02); with the linear block Ā of IA and g = w·e, the parent receives
///     Xᵀ(IA − U Uᵀ/d)X = [eᵀĀe − g²/d, (Āe − w g/d)ᵀ; Āe − w g/d, Ā − w wᵀ/d] and
///     Xᵀ(pA + Ia c + U u/d) = [−τ_i + e·b − g ρ_i, b − w ρ_i], b = pA_lin + Ā c_i;
///  3. outward: ω̇ and φ̈_i = r_i = u_i/d_i + (w/d_i)·(X a_{i−1} + c_i)_lin (ω̇_i = −r_i).
/// Each update is written as (terms free of 1/d) − (product)·(1/d), which keeps the division the
/// only long step on the inward recursion. When ẍ is known (acceleration input; simplified model
/// ẍ = F / (m0 + Σm)) the cart is a moving base; the cart force is then
/// F = IA_0,11 ẍ + IA_0,12 g + pA_0,1 + δ_0 ẋ (simplified: (m0 + Σm) ẍ).
/// Output: absolute angles θ̈_i = s φ̈_i, relative θ̈_i = s (φ̈_i − φ̈_{i−1}).
///
/// Scalars: double, float, long double, and autodiff scalars whose derivative vectors all have
/// the same size (fixed-size derivatives, or unseeded); forward_dynamics sends seeded
/// run-time-size autodiff to forward_dynamics_crba instead.
/// Workspace: data.sin_phi/cos_phi hold the link directions, data.dpsi ψ̇, data.a (c_i, ω_i),
/// data.f pA_i and data.v pass 3's coefficients (u/d, w/d); IA_i lives in registers (a chain
/// has one child per body). No allocation. Unlike forward_dynamics_crba it leaves data.M and
/// data.h untouched.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& aba(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                             const Eigen::MatrixBase<DQ>& q,
                                             const Eigen::MatrixBase<DV>& v, const Scalar& u) {
  detail::require_arguments(model.nv(), q, v, u);
  return detail::aba_unchecked(model, data, q, v, u);
}

}  // namespace ipend
