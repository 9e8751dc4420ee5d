// SPDX-License-Identifier: MIT
#pragma once

#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// Joint-space inertia matrix M(q) by the composite-rigid-body algorithm (RBDA Table 6.2),
/// in user coordinates, all entries filled: the kinetic energy is T = ½ vᵀ M(q) v.
/// In the simplified model (docs/MODEL.md §5) row 0 is (m0 + Σm, 0, …, 0), so M is not symmetric.
template <typename Scalar, int N, typename DQ>
const typename Data<Scalar, N>::MatrixV& crba(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                              const Eigen::MatrixBase<DQ>& q) {
  using Mat3 = spatial::Mat3<Scalar>;
  using Vec3 = spatial::Vec3<Scalar>;
  joint_angles(model, data, q);
  const int n = model.links();
  for (int i = 0; i <= n; ++i)
    data.IC[i] = spatial::inertia_on_axis(model.mass()(i), model.first_moment()(i),
                                          model.pivot_inertia()(i));
  for (int i = n; i >= 1; --i) {
    const Mat3 X = Xup(model, data, i).matrix();
    data.IC[i - 1].noalias() += X.transpose() * data.IC[i] * X;
  }
  for (int i = 0; i <= n; ++i) {
    Vec3 F = data.IC[i] * spatial::joint_axis<Scalar>(i);
    data.M(i, i) = spatial::joint_component(i, F);
    for (int j = i; j >= 1; --j) {
      F = Xup(model, data, j).apply_transpose(F);
      data.M(i, j - 1) = data.M(j - 1, i) = spatial::joint_component(j - 1, F);
    }
  }
  inertia_to_user(model, data.M);
  if (model.simplified()) {
    data.M.row(0).setZero();
    data.M(0, 0) = model.total_mass();
  }
  return data.M;
}

}  // namespace ipend
