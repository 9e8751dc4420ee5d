// SPDX-License-Identifier: MIT
#pragma once

#include "ipend/model/coordinates.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/model/model.hpp"

namespace ipend {
namespace detail {

/// Recursive Newton–Euler on the canonical chain (RBDA Table 5.1) with gravity as a fictitious
/// upward base acceleration a_0 = [0, ẍ, g]: τ = M_ψ ψ̈ + C_ψ ψ̇ + g_ψ into data.tau, from
/// data.dpsi (ψ̇) and data.ddpsi (ψ̈). joint_angles must have run.
template <typename Scalar, int N>
void rnea_pass(const Model<Scalar, N>& model, Data<Scalar, N>& data, const Scalar& gravity) {
  using Vec3 = spatial::Vec3<Scalar>;
  const int n = model.links();
  const Vec3 S = spatial::joint_axis<Scalar>(1);
  data.v.col(0) = Vec3(Scalar(0), data.dpsi(0), Scalar(0));
  data.a.col(0) = Vec3(Scalar(0), data.ddpsi(0), gravity);
  data.f.col(0) = Vec3(Scalar(0), model.mass()(0) * data.ddpsi(0), model.mass()(0) * gravity);
  for (int i = 1; i <= n; ++i) {
    const spatial::JointTransform<Scalar> X = Xup(model, data, i);
    const Vec3 vJ = S * data.dpsi(i);
    data.v.col(i) = X.apply(data.v.col(i - 1)) + vJ;
    data.a.col(i) = X.apply(data.a.col(i - 1)) + S * data.ddpsi(i) + spatial::crm<Scalar>(data.v.col(i), vJ);
    const Scalar &m = model.mass()(i), &h = model.first_moment()(i), &Io = model.pivot_inertia()(i);
    data.f.col(i) = spatial::inertia_times<Scalar>(m, h, Io, data.a.col(i)) +
                    spatial::crf<Scalar>(data.v.col(i), spatial::inertia_times<Scalar>(m, h, Io, data.v.col(i)));
  }
  for (int i = n; i >= 1; --i) {
    data.tau(i) = spatial::joint_component<Scalar>(i, data.f.col(i));
    data.f.col(i - 1) += Xup(model, data, i).apply_transpose(data.f.col(i));
  }
  data.tau(0) = data.f(1, 0);
}

/// data.tau in joint space → user coordinates into out, with the simplified cart row m_tot ẍ.
template <typename Scalar, int N, typename DOut>
void finish_forces(const Model<Scalar, N>& model, Data<Scalar, N>& data, const Scalar& xdd,
                   Eigen::MatrixBase<DOut>& out) {
  out = data.tau;
  forces_to_user(model, out);
  if (model.simplified()) out(0) = model.total_mass() * xdd;
}

}  // namespace detail

/// Inverse dynamics by recursive Newton–Euler: Q = M(q) q̈ + h(q, v), friction included.
template <typename Scalar, int N, typename DQ, typename DV, typename DA>
const typename Data<Scalar, N>::VectorV& rnea(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                              const Eigen::MatrixBase<DQ>& q,
                                              const Eigen::MatrixBase<DV>& v,
                                              const Eigen::MatrixBase<DA>& qdd) {
  joint_angles(model, data, q);
  detail::require_vector("v", v, model.nv());
  detail::require_vector("qdd", qdd, model.nv());
  to_joint_rates(model, v, data.dpsi);
  to_joint_rates(model, qdd, data.ddpsi);
  detail::rnea_pass(model, data, model.gravity());
  detail::add_friction(model, data);
  detail::finish_forces(model, data, Scalar(qdd(0)), data.Q);
  return data.Q;
}

/// Bias forces h(q, v) = C(q, v) v + g(q) + ∂D/∂v (Coriolis, centrifugal, gravity, friction) by
/// the textbook RNEA: inverse dynamics at q̈ = 0. In the simplified model h_0 = 0 and there is no
/// friction. The reference for bias_forces (lagrangian_form.hpp), which is faster.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& bias_forces_rnea(const Model<Scalar, N>& model,
                                                          Data<Scalar, N>& data,
                                                          const Eigen::MatrixBase<DQ>& q,
                                                          const Eigen::MatrixBase<DV>& v) {
  joint_angles(model, data, q);
  detail::require_vector("v", v, model.nv());
  to_joint_rates(model, v, data.dpsi);
  data.ddpsi.setZero();
  detail::rnea_pass(model, data, model.gravity());
  detail::add_friction(model, data);
  detail::finish_forces(model, data, Scalar(0), data.h);
  return data.h;
}

/// Gravity forces g(q) = ∂V/∂q: inverse dynamics at v = 0, q̈ = 0.
template <typename Scalar, int N, typename DQ>
const typename Data<Scalar, N>::VectorV& gravity_forces(const Model<Scalar, N>& model,
                                                        Data<Scalar, N>& data,
                                                        const Eigen::MatrixBase<DQ>& q) {
  joint_angles(model, data, q);
  data.dpsi.setZero();
  data.ddpsi.setZero();
  detail::rnea_pass(model, data, model.gravity());
  detail::finish_forces(model, data, Scalar(0), data.g);
  return data.g;
}

}  // namespace ipend
