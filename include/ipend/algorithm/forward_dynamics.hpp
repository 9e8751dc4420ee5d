// SPDX-License-Identifier: MIT
#pragma once

#include <type_traits>

#include "ipend/algorithm/aba.hpp"
#include "ipend/algorithm/closed_form.hpp"
#include "ipend/algorithm/crba.hpp"
#include "ipend/algorithm/rnea.hpp"

namespace ipend {

/// Forward dynamics by the textbook CRBA + RNEA (crba, bias_forces_rnea) + Cholesky:
/// q̈ = M⁻¹(Q − h), Q = (F, 0, …, 0).
///
/// u is the model's input: the cart force F for `input: force`, the cart acceleration ẍ for
/// `input: acceleration`. When ẍ is known (acceleration input, or the simplified model's
/// ẍ = F / (m0 + Σm)), the link rows M_θθ θ̈ = −h_θ − M_θx ẍ are solved for θ̈ (docs/MODEL.md §5).
/// data.force receives the cart force: u itself, or the force that produces ẍ.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& forward_dynamics_crba(const Model<Scalar, N>& model,
                                                               Data<Scalar, N>& data,
                                                               const Eigen::MatrixBase<DQ>& q,
                                                               const Eigen::MatrixBase<DV>& v,
                                                               const Scalar& u) {
  detail::require_finite("u", u);
  crba(model, data, q);
  bias_forces_rnea(model, data, q, v);
  const int n = model.links();
  if (model.input() == Input::force && !model.simplified()) {
    data.qdd = -data.h;
    data.qdd(0) += u;
    data.llt.compute(data.M);
    data.llt.solveInPlace(data.qdd);
    data.force = u;
    return data.qdd;
  }
  const Scalar xdd = model.input() == Input::acceleration ? u : Scalar(u / model.total_mass());
  data.Mlinks = data.M.bottomRightCorner(n, n);
  data.rhs_links = -data.h.tail(n);
  data.rhs_links.noalias() -= data.M.col(0).tail(n) * xdd;
  data.llt_links.compute(data.Mlinks);
  data.llt_links.solveInPlace(data.rhs_links);
  data.qdd(0) = xdd;
  data.qdd.tail(n) = data.rhs_links;
  data.force = model.input() == Input::force ? u : Scalar(data.M.row(0).dot(data.qdd) + data.h(0));
  return data.qdd;
}

namespace detail {

/// True for Eigen::AutoDiffScalar with a run-time derivative size: Eigen cannot combine an empty
/// derivative vector (a model parameter) with a sized one inside a compound expression, so such
/// scalars take the CRBA path, whose code is written for them (tests/test_autodiff.cpp).
template <typename T>
struct is_dynamic_autodiff : std::false_type {};
template <typename D>
struct is_dynamic_autodiff<Eigen::AutoDiffScalar<D>>
    : std::bool_constant<std::decay_t<D>::SizeAtCompileTime == Eigen::Dynamic> {};

/// forward_dynamics without its argument checks, for callers that have checked the sizes and
/// finiteness of q and v, and u, themselves (the simulation's right-hand side checks its state z
/// and the input once).
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& forward_dynamics_unchecked(const Model<Scalar, N>& model,
                                                                    Data<Scalar, N>& data,
                                                                    const Eigen::MatrixBase<DQ>& q,
                                                                    const Eigen::MatrixBase<DV>& v,
                                                                    const Scalar& u) {
  if constexpr (is_dynamic_autodiff<Scalar>::value) {
    return forward_dynamics_crba(model, data, q, v, u);
  } else if constexpr (N != Eigen::Dynamic) {
    if constexpr (N <= closed_form_max_links)
      return closed_form_unchecked(model, data, q, v, u);
    else
      return aba_unchecked(model, data, q, v, u);
  } else {
    if (model.links() <= closed_form_max_links) return closed_form_unchecked(model, data, q, v, u);
    return aba_unchecked(model, data, q, v, u);
  }
}

}  // namespace detail

/// Forward dynamics q̈ = f(q, v, u); see forward_dynamics_crba for u and data.force. Dispatches by
/// the number of links n (measured in bench/, see docs/PERFORMANCE.md): closed_form_dynamics for
/// n ≤ closed_form_max_links (2), aba (O(n)) above; forward_dynamics_crba (O(n³)) is slower at
/// every n and serves autodiff scalars with run-time derivative size, which always take it.
/// Only data.qdd and data.force are results; other members of data are workspace.
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& forward_dynamics(const Model<Scalar, N>& model,
                                                          Data<Scalar, N>& data,
                                                          const Eigen::MatrixBase<DQ>& q,
                                                          const Eigen::MatrixBase<DV>& v,
                                                          const Scalar& u) {
  detail::require_arguments(model.nv(), q, v, u);
  return detail::forward_dynamics_unchecked(model, data, q, v, u);
}

}  // namespace ipend
