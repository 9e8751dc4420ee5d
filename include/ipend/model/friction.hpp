// SPDX-License-Identifier: MIT
#pragma once

/// The friction law, in one place (as MuJoCo's engine_passive.c owns every passive force; docs/MODEL.md
/// §4). Joint j (0 = the cart) has a rate ω_j: ω_0 = ẋ, and for link j the absolute rate φ̇_j
/// (`friction: absolute`) or the joint rate ψ̇_j = φ̇_j − φ̇_{j−1} (`relative`, φ̇_0 = 0), φ the
/// absolute link angles (coordinates.hpp). The law gives the generalized force conjugate to ω_j,
///   Q_j(ω_j) = δ_j ω_j + c_j tanh(ω_j / v_c)
/// (viscous δ_j and smooth Coulomb c_j, v_c the model's coulomb_velocity; Q_j = ∂D/∂ω_j of the
/// dissipation function D = Σ_j ½ δ_j ω_j² + c_j v_c ln cosh(ω_j / v_c)), its slope ∂Q_j/∂ω_j and
/// the power Σ_j ω_j Q_j ≥ 0 it dissipates. The equations of motion subtract Q, mapped to the
/// user's coordinates by the chain rule of ω(q̇). A model with every c_j = 0 runs exactly the
/// viscous law's operations (Model::has_coulomb).
///
/// Every algorithm calls these kernels inside its own fused loop (rnea.hpp, aba.hpp,
/// closed_form.hpp, lagrangian_form.hpp, derivatives.hpp, simulate.hpp's energy report), so a
/// new law is written here only. The symbolic export prints the law in
/// io/equations (its friction terms) and MJCF maps δ_j to MuJoCo's joint damping (io/mjcf.hpp;
/// Coulomb friction has no MJCF equivalent there and is refused).

#include "ipend/model/model.hpp"

namespace ipend {

/// ω_j from the link rates w = (ẋ, φ̇_1, …, φ̇_n) (detail::to_link_rates): ω_0 = ẋ; ω_j = φ̇_j
/// (absolute friction) or φ̇_j − φ̇_{j−1} (relative; ω_1 = φ̇_1).
template <typename Scalar, int N, typename DW>
IPEND_ALWAYS_INLINE Scalar friction_rate(const Model<Scalar, N>& model, const DW& w, int j) {
  if (j == 0 || model.absolute_friction() || j == 1) return Scalar(w(j));
  return Scalar(w(j) - w(j - 1));
}

/// tanh(ω / v_c): the shape of the Coulomb law (Q_j = δ_j ω + c_j · coulomb_shape), and so the
/// regressor's column of c_j (algorithm/regressor.hpp).
template <typename ModelScalar, int N, typename Rate>
IPEND_ALWAYS_INLINE Rate coulomb_shape(const Model<ModelScalar, N>& model, const Rate& rate) {
  using std::tanh;
  return Rate(tanh(Rate(rate / model.coulomb_velocity())));
}

/// Q(ω) = δ ω + c tanh(ω / v_c) from the coefficients δ, c, v_c (Coulomb: whether c may be
/// nonzero; without it, Q = δ ω exactly): friction_force's law for callers that hold the
/// coefficients themselves, e.g. one set per SIMD lane (closed_form.hpp's LaneConstants).
template <typename Coefficient, typename Rate>
IPEND_ALWAYS_INLINE Rate friction_law(bool coulomb, const Coefficient& delta, const Coefficient& c,
                                      const Coefficient& v_c, const Rate& rate) {
  using std::tanh;
  if (!coulomb) return Rate(delta * rate);
  return Rate(delta * rate + c * Rate(tanh(Rate(rate / v_c))));
}

/// Q_j(ω) = δ_j ω + c_j tanh(ω / v_c): joint j's friction force at its rate ω (opposing it in the
/// equations).
template <typename ModelScalar, int N, typename Rate>
IPEND_ALWAYS_INLINE Rate friction_force(const Model<ModelScalar, N>& model, int j, const Rate& rate) {
  return friction_law(model.has_coulomb(), model.damping()(j), model.coulomb()(j),
                      model.coulomb_velocity(), rate);
}

/// ∂Q_j/∂ω at ω: δ_j + (c_j / v_c) (1 − tanh²(ω / v_c)).
template <typename ModelScalar, int N, typename Rate>
IPEND_ALWAYS_INLINE ModelScalar friction_slope(const Model<ModelScalar, N>& model, int j,
                                               const Rate& rate) {
  if (!model.has_coulomb()) return model.damping()(j);
  const ModelScalar t = coulomb_shape(model, ModelScalar(rate));
  return ModelScalar(model.damping()(j) +
                     model.coulomb()(j) / model.coulomb_velocity() * (ModelScalar(1) - t) *
                         (ModelScalar(1) + t));
}

/// ∂Q_j/∂ω_j of joint j at the link rates w: friction_slope at ω_j = friction_rate(model, w, j),
/// the rate formed only when the law depends on it (a viscous slope is the constant δ_j).
template <typename Scalar, int N, typename DW>
IPEND_ALWAYS_INLINE Scalar joint_friction_slope(const Model<Scalar, N>& model, const DW& w, int j) {
  if (!model.has_coulomb()) return model.damping()(j);
  return friction_slope(model, j, friction_rate(model, w, j));
}

/// The power 2D(v) = Σ_j ω_j Q_j(ω_j) the friction takes (docs/MODEL.md §4), ω_j from the
/// user rates v by the model's angle convention (the frame's sign and reference drop out: the
/// law is odd, and the power a product of two odd functions of the rate).
template <typename Scalar, int N, typename V>
Scalar friction_power(const Model<Scalar, N>& model, const V& v) {
  const int n = model.links();
  Scalar p = friction_force(model, 0, Scalar(v(0))) * v(0), previous(0);
  for (int i = 1; i <= n; ++i) {
    // absolute rate φ̇_i and joint rate ψ̇_i = φ̇_i − φ̇_{i−1} (up to one sign for all links)
    const Scalar phi_rate = model.uses_absolute_angles() ? Scalar(v(i)) : previous + v(i);
    const Scalar joint_rate = phi_rate - previous;
    const Scalar r = model.absolute_friction() ? phi_rate : joint_rate;
    p += friction_force(model, i, r) * r;
    previous = phi_rate;
  }
  return p;
}

namespace detail {

/// Adds the friction forces conjugate to the canonical chain's joint angles ψ to data.tau, from
/// data.dpsi (ψ̇): Q_0(ẋ), and Q_i(ψ̇_i) (relative friction) or Σ_{k≥i} Q_k(φ̇_k) with
/// φ̇_k = Σ_{l≤k} ψ̇_l (absolute friction).
template <typename Scalar, int N>
void add_friction(const Model<Scalar, N>& model, Data<Scalar, N>& data) {
  const int n = model.links();
  data.tau(0) += friction_force(model, 0, Scalar(data.dpsi(0)));
  if (!model.absolute_friction()) {
    for (int i = 1; i <= n; ++i) data.tau(i) += friction_force(model, i, Scalar(data.dpsi(i)));
    return;
  }
  Scalar phidot(0);
  for (int i = 1; i <= n; ++i) {
    phidot += data.dpsi(i);
    data.work(i) = friction_force(model, i, phidot);
  }
  Scalar suffix(0);
  for (int i = n; i >= 1; --i) {
    suffix += data.work(i);
    data.tau(i) += suffix;
  }
}

}  // namespace detail

}  // namespace ipend
