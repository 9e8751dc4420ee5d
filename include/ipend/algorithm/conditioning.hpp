// SPDX-License-Identifier: MIT
#pragma once

/// How well conditioned M(q) is: a cheap estimate at q, and whether a model can be ill-conditioned
/// anywhere (docs/MODEL_FILES.md, "Ill-conditioned models"). Nothing here runs inside
/// forward_dynamics: callers ask.

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "ipend/algorithm/articulated.hpp"
#include "ipend/core/trig.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// The estimate above which the command-line tool and the Python one-state calls warn: q̈ of
/// forward_dynamics keeps about 16 − log10 κ̂ of double's digits (measured relative error at most
/// 1.2 κ̂·ε), so fewer than about 4 above 1e12 (docs/MODEL_FILES.md, "Ill-conditioned models").
inline constexpr double mass_matrix_condition_threshold = 1e12;

/// Estimated condition number of M(q), O(n), no allocation, no workspace:
///   κ̂(q) = max( M_00 / D_0,  max_{i≥1} α_i / d_i,  bᵀ M_φ⁻¹ b / bᵀ D⁻¹ b ),
/// with M_φ the mass matrix in x and the absolute angles φ, D = diag(M_φ) its diagonal, which is
/// constant (M_00 = m0 + Σ m, M_ii = α_i = Io_i + L_i² Σ_{k>i} m_k, Model::alpha), and the pivots
/// of its articulated-body factorization (aba's inward pass): d_i = IA_i,00, the inertia about
/// pivot i with the links inside i held and those outside free, D_0 = IA_0,11 the cart's
/// articulated mass. The last term is a probe in the same pass: b_i = ±√M_ii, each sign chosen as
/// the pass reaches joint i to make its articulated force u_i larger (the LINPACK condition
/// estimator's rule), and bᵀ M_φ⁻¹ b = Σ u_i² / d_i (+ u_0² / D_0). With a known cart
/// acceleration (`input: acceleration`, the simplified model) only the link block is solved and
/// every cart term is left out.
///
/// With S = D^{-1/2} M_φ D^{-1/2}, the pivot terms are (S_{≥i}⁻¹)_ii (trailing blocks) and the
/// probe a Rayleigh quotient of S⁻¹, so 1 ≤ κ̂ ≤ λ_max(S⁻¹) ≤ cond₂(S) ≤ nv λ_max(S⁻¹); by van der
/// Sluis cond₂(S) ≤ nv cond₂(M_φ), and M_φ is the user's M for absolute angles up to signs. The
/// pivots alone miss modes that need the cart held (two links folded over a heavy tip: 1e4 low);
/// the probe finds them (measured within 20× of λ_max(S⁻¹), tests/test_conditioning.cpp). Unlike
/// cond₂(M), κ̂ does not change with the unit of length, and it measures what q̈ loses: the
/// pivots are formed by cancelling terms of size M_ii, so forward_dynamics' q̈ keeps about
/// 16 − log10 κ̂ digits in double. Computed in Scalar, it saturates near 1/ε once a pivot is all
/// rounding error, and is +∞ when a pivot comes out ≤ 0 or NaN (M numerically singular).
template <typename Scalar, int N, typename DQ>
Scalar mass_matrix_condition_estimate(const Model<Scalar, N>& model,
                                      const Eigen::MatrixBase<DQ>& q) {
  using std::sqrt;
  detail::require_vector("q", q, model.nv());
  const int n = model.links();
  const bool absolute = model.uses_absolute_angles();
  const Scalar& sgn = model.sign();
  const typename Data<Scalar, N>::VectorV &len = model.length(), &alpha = model.alpha();
  const Scalar infinity(std::numeric_limits<double>::infinity());
  // φ_i − φ_ref = s θ_i (absolute) or s Σ_{k≤i} θ_k (relative), taken from the tip inward.
  Scalar theta_sum(0);
  if (!absolute)
    for (int i = 1; i <= n; ++i) theta_sum += q(i);
  Scalar sp, cp;
  detail::sin_cos_quarter(Scalar(sgn * (absolute ? Scalar(q(n)) : theta_sum)), model.quarter(), sp,
                          cp);
  // IA_n = I_n, then IA_{i−1} = I_{i−1} + Xᵀ(IA_i − U Uᵀ/d_i)X as in aba's pass 2 (e = the shift
  // from pivot i−1 to pivot i); the probe's articulated force pA (P..) follows aba's pA with no
  // velocity terms, τ_i = Σ_{k≥i} b_k the joint torque of the angle forces b.
  detail::ArticulatedInertia<Scalar> IA = detail::body_inertia(model, n, cp, sp);
  Scalar P0(0), P1(0), P2(0), tau(0), energy(0), worst(1);
  for (int i = n; i >= 1; --i) {
    const Scalar inv_d = Scalar(1) / IA.A00;
    const Scalar ratio = alpha(i) * inv_d;
    if (!(ratio > Scalar(0))) return infinity;
    if (ratio > worst) worst = ratio;
    const Scalar w = sqrt(alpha(i));
    tau += tau + P0 >= Scalar(0) ? w : Scalar(-w);
    const Scalar u = tau + P0, rho = u * inv_d;
    energy += u * rho;
    if (i > 1) {
      if (!absolute) theta_sum -= q(i);
      detail::sin_cos_quarter(Scalar(sgn * (absolute ? Scalar(q(i - 1)) : theta_sum)),
                              model.quarter(), sp, cp);
    } else {
      sp = Scalar(0);  // the cart: no length, no first moment
      cp = Scalar(1);
    }
    const Scalar ex = -len(i - 1) * cp, ey = len(i - 1) * sp;
    const Scalar g = IA.A01 * ex + IA.A02 * ey;
    P0 = ((ex * P1 + ey * P2) - tau) - g * rho;
    P1 -= IA.A01 * rho;
    P2 -= IA.A02 * rho;
    detail::articulated_inward_step(model, i, IA, inv_d, ex, ey, g, cp, sp);
  }
  Scalar probes(n);
  if (model.input() == Input::force && !model.simplified()) {
    const Scalar ratio = model.total_mass() / IA.A11;
    if (!(ratio > Scalar(0))) return infinity;
    if (ratio > worst) worst = ratio;
    const Scalar w = sqrt(model.total_mass());
    const Scalar u = (P1 <= Scalar(0) ? w : Scalar(-w)) - P1;
    energy += u * u / IA.A11;
    probes += Scalar(1);
  }
  const Scalar probe = energy / probes;
  if (probe > worst) worst = probe;
  return worst;
}

/// Whether mass_matrix_condition_estimate can exceed `threshold` at some q, from the model alone:
/// 4 nv · Model::carried_inertia_ratio() > threshold. Its pivot terms are ≤ the ratio at every q
/// (proved there); the probe, ≤ λ_max(S⁻¹), stayed below nv times it wherever measured (0.44 nv
/// on the tests' folded chains; one link: at most 2 = nv times, as M's 2 × 2 form shows), so the
/// factor 4 is a margin, measured, not proved. False for every model of examples/models by 8 orders
/// of magnitude: a caller that checks every call (the Python bindings) pays one comparison for
/// them.
template <typename Scalar, int N>
bool may_be_ill_conditioned(const Model<Scalar, N>& model,
                            double threshold = mass_matrix_condition_threshold) {
  return 4.0 * model.nv() * value_of(model.carried_inertia_ratio()) > threshold;
}

/// The words of a warning for an estimate above mass_matrix_condition_threshold, e.g.
/// "M(q) is ill-conditioned (condition estimate 3.6e+15 > 1e+12): qdd may have no correct digits
/// (docs/MODEL_FILES.md, …)" or "… qdd may keep only about 3 of double's 16 digits …"; an
/// infinite estimate reads "(singular in double precision: condition estimate inf > 1e+12)".
/// `where` (" at states[2]") follows "ill-conditioned"; without `digits` the part on qdd's digits
/// is left out (for an error that says qdd is not finite).
inline std::string ill_conditioned_message(double estimate, const std::string& where = "",
                                           bool digits = true) {
  char text[96];
  std::snprintf(text, sizeof text, "(%scondition estimate %.2g > %.0e)",
                std::isfinite(estimate) ? "" : "singular in double precision: ", estimate,
                mass_matrix_condition_threshold);
  const double left = std::floor(16.0 - std::log10(estimate));
  const std::string kept = left >= 1.0 ? ": qdd may keep only about " +
                                             std::to_string(static_cast<int>(left)) +
                                             " of double's 16 digits"
                                       : std::string(": qdd may have no correct digits");
  return "M(q) is ill-conditioned" + where + " " + text + (digits ? kept : std::string()) +
         " (docs/MODEL_FILES.md, \"Ill-conditioned models\")";
}

}  // namespace ipend
