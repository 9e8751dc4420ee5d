// SPDX-License-Identifier: MIT
#pragma once

/// The articulated-body inward step of the planar chain, shared by aba.hpp (pass 2),
/// derivatives.hpp (the factorization of M_φ) and conditioning.hpp (the estimate's pivots).
/// Body i's quantities are taken at its pivot in world-aligned axes (aba.hpp): its inertia is
///   I_i = [Io_i h_a h_b; h_a m_i 0; h_b 0 m_i],  (h_a, h_b) = h_i (−cos φ_i, sin φ_i),
/// the hinge axis S = [−1, 0, 0], and the transform from pivot i−1 to pivot i a pure shift by
/// e = L_{i−1} (−cos φ_{i−1}, sin φ_{i−1}). With IA_i's linear block Ā, w = (IA_01, IA_02),
/// d_i = IA_00 and g = w·e,
///   IA_{i−1} = I_{i−1} + Xᵀ(IA_i − U Uᵀ/d_i)X
///            = I_{i−1} + [eᵀĀe − g²/d, (Āe − w g/d)ᵀ; Āe − w g/d, Ā − w wᵀ/d],
/// each entry written as (terms free of 1/d) − (product)·(1/d), so the division is the only long
/// step of the recursion. The caller keeps IA in a local ArticulatedInertia (registers: a chain
/// has one child per body) and does its own force terms around the step.

#include "ipend/model/model.hpp"

namespace ipend {
namespace detail {

/// IA = [A00 A01 A02; A01 A11 A12; A02 A12 A22] of one body, symmetric.
template <typename Scalar>
struct ArticulatedInertia {
  Scalar A00, A01, A02, A11, A12, A22;
};

/// I_i of body i (its inertia at its pivot, link direction cos φ_i = cp, sin φ_i = sp): the
/// articulated inertia of the tip body, IA_n = I_n.
template <typename Scalar, int N>
IPEND_ALWAYS_INLINE ArticulatedInertia<Scalar> body_inertia(const Model<Scalar, N>& model, int i,
                                                            const Scalar& cp, const Scalar& sp) {
  return {model.pivot_inertia()(i), -model.first_moment()(i) * cp, model.first_moment()(i) * sp,
          model.mass()(i),          Scalar(0),                     model.mass()(i)};
}

/// IA ← IA_{i−1} from IA = IA_i, with inv_d = 1/IA_00, the shift (ex, ey) from pivot i−1 to
/// pivot i, g = IA_01 ex + IA_02 ey and the parent body's direction (cp, sp) = (cos, sin) φ_{i−1}
/// (for the cart, i − 1 = 0: its mass and no first moment or inertia).
template <typename Scalar, int N>
IPEND_ALWAYS_INLINE void articulated_inward_step(const Model<Scalar, N>& model, int i,
                                                 ArticulatedInertia<Scalar>& IA,
                                                 const Scalar& inv_d, const Scalar& ex,
                                                 const Scalar& ey, const Scalar& g,
                                                 const Scalar& cp, const Scalar& sp) {
  const Scalar Ae0 = IA.A11 * ex + IA.A12 * ey, Ae1 = IA.A12 * ex + IA.A22 * ey;
  const Scalar &mp = model.mass()(i - 1), &hp = model.first_moment()(i - 1);
  const Scalar n00 = (model.pivot_inertia()(i - 1) + (Ae0 * ex + Ae1 * ey)) - (g * g) * inv_d;
  const Scalar n01 = (Ae0 - hp * cp) - (IA.A01 * g) * inv_d;
  const Scalar n02 = (Ae1 + hp * sp) - (IA.A02 * g) * inv_d;
  const Scalar n11 = (mp + IA.A11) - (IA.A01 * IA.A01) * inv_d;
  const Scalar n12 = IA.A12 - (IA.A01 * IA.A02) * inv_d;
  const Scalar n22 = (mp + IA.A22) - (IA.A02 * IA.A02) * inv_d;
  IA.A00 = n00;
  IA.A01 = n01;
  IA.A02 = n02;
  IA.A11 = n11;
  IA.A12 = n12;
  IA.A22 = n22;
}

}  // namespace detail
}  // namespace ipend
