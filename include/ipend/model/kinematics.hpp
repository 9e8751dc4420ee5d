// SPDX-License-Identifier: MIT
#pragma once

#include <limits>

#include "ipend/core/trig.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// Pivots p_1 = (x, 0), p_{i+1} = p_i + L_i e_i with e_i = (sin φ_i, cos φ_i) (p_{n+1} is the
/// tip), CoGs p_i + c_i e_i and weight centres p_i + pos_i e_i (NaN where a link has no weight),
/// into data.pivots, data.cogs, data.weights.
template <typename Scalar, int N, typename DQ>
void positions(const Model<Scalar, N>& model, Data<Scalar, N>& data, const Eigen::MatrixBase<DQ>& q) {
  using std::cos;
  using std::sin;
  absolute_angles(model, data, q);
  const int n = model.links();
  data.pivots.col(0) << q(0), Scalar(0);
  for (int i = 1; i <= n; ++i) {
    Eigen::Matrix<Scalar, 2, 1> e;
    if (model.uses_absolute_angles() || i == 1)
      detail::sin_cos_quarter(Scalar(model.sign() * q(i)), model.quarter(), e(0), e(1));
    else
      e << sin(data.phi(i - 1)), cos(data.phi(i - 1));
    data.cogs.col(i - 1) = data.pivots.col(i - 1) + model.com()(i) * e;
    if (model.has_weight(i))
      data.weights.col(i - 1) = data.pivots.col(i - 1) + model.weight_position()(i) * e;
    else
      data.weights.col(i - 1).setConstant(Scalar(std::numeric_limits<double>::quiet_NaN()));
    data.pivots.col(i) = data.pivots.col(i - 1) + model.length()(i) * e;
  }
}

// Autodiff note: `a += b` needs b evaluated to Scalar, so that AutoDiffScalar can size a's
// derivatives to b's when a has none yet (Eigen's make_coherent works on plain vectors only).

/// Potential energy V = g Σ_i (m_i y_ci + m_w y_w), zero at the pivot height y = 0.
template <typename Scalar, int N, typename DQ>
Scalar potential_energy(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                        const Eigen::MatrixBase<DQ>& q) {
  using std::cos;
  absolute_angles(model, data, q);
  Scalar V(0), y(0);
  for (int i = 1; i <= model.links(); ++i) {
    const Scalar cphi = cos(data.phi(i - 1));
    V += Scalar(model.mass()(i) * y + model.first_moment()(i) * cphi);
    y += Scalar(model.length()(i) * cphi);
  }
  return model.gravity() * V;
}

/// Kinetic energy T = ½ m0 ẋ² + Σ_i ½ v_iᵀ I_i v_i from the body velocities of the chain.
template <typename Scalar, int N, typename DQ, typename DV>
Scalar kinetic_energy(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                      const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& v) {
  using Vec3 = spatial::Vec3<Scalar>;
  joint_angles(model, data, q);
  detail::require_vector("v", v, model.nv());
  to_joint_rates(model, v, data.dpsi);
  Vec3 vb(Scalar(0), data.dpsi(0), Scalar(0));
  Scalar T = model.mass()(0) * vb(1) * vb(1);
  for (int i = 1; i <= model.links(); ++i) {
    vb = Xup(model, data, i).apply(vb) + spatial::joint_axis<Scalar>(i) * data.dpsi(i);
    T += vb.dot(spatial::inertia_times<Scalar>(model.mass()(i), model.first_moment()(i),
                                               model.pivot_inertia()(i), vb));
  }
  return Scalar(0.5) * T;
}

}  // namespace ipend
