// SPDX-License-Identifier: MIT
#pragma once

/// The coordinate maps, in one place. The user's coordinates are q = (x, θ_1, …, θ_n) in the
/// model's frame (reference φ_ref = quarter · π/2, direction s = ±1) and angle convention
/// (absolute θ_i, or relative to the parent link). Two families of internal coordinates:
///  - the canonical chain's joint angles ψ (crba.hpp, rnea.hpp): ψ = ψ_ref + T q, with
///    ψ_1 = φ_ref + s θ_1 and, for absolute angles, ψ_i = s (θ_i − θ_{i−1}), for relative
///    angles ψ_i = s θ_i; forces map back by Tᵀ;
///  - the absolute link angles φ (aba.hpp, lagrangian_form.hpp, derivatives.hpp,
///    kinematics.hpp): (x, φ) = (x, φ_ref + s E θ), E = I (absolute angles) or the lower
///    triangle of ones (relative); forces map back by Eᵀ.
/// Plus wrap_angle, the one way an angle is brought into (−π, π], and the state error with
/// wrapped angles.

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "ipend/core/trig.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// The names of the state z = (q, v) in every file and table: x, theta1 … thetaN, x_dot,
/// theta1_dot … thetaN_dot (the run, plan and input files build their headers from these).
inline std::vector<std::string> state_names(int links) {
  std::vector<std::string> names{"x"};
  for (int i = 1; i <= links; ++i) names.push_back("theta" + std::to_string(i));
  names.push_back("x_dot");
  for (int i = 1; i <= links; ++i) names.push_back("theta" + std::to_string(i) + "_dot");
  return names;
}

/// The indices into z of the comma-separated state names `names` (state_names: "x,theta1"
/// → {0, 1}), in their order. Throws InvalidArgument naming `field` for a name that is not a
/// state of a `links`-link model, a name given twice, or an empty list.
inline std::vector<int> state_indices(int links, const std::string& names, const std::string& field) {
  const std::vector<std::string> all = state_names(links);
  std::vector<int> indices;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = names.find(',', start);
    const std::string name = names.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto at = std::find(all.begin(), all.end(), name);
    if (at == all.end())
      throw InvalidArgument(field + ": '" + detail::shown(name) + "' is not a state of this model (x, theta1..theta" +
                            std::to_string(links) + ", x_dot, theta1_dot..)");
    const int index = static_cast<int>(at - all.begin());
    if (std::find(indices.begin(), indices.end(), index) != indices.end())
      throw InvalidArgument(field + ": '" + name + "' is named twice");
    indices.push_back(index);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return indices;
}

/// ψ̇ = T v (or ψ̈ = T q̈, or ψ − ψ_ref = T q): x unchanged; absolute angles ψ̇_1 = s θ̇_1,
/// ψ̇_i = s(θ̇_i − θ̇_{i−1}); relative angles ψ̇_i = s θ̇_i.
template <typename Scalar, int N, typename DV, typename DOut>
void to_joint_rates(const Model<Scalar, N>& model, const Eigen::MatrixBase<DV>& v,
                    Eigen::MatrixBase<DOut>& out) {
  const int n = model.links();
  const Scalar& s = model.sign();
  out(0) = v(0);
  if (model.uses_absolute_angles()) {
    out(1) = s * v(1);
    out.tail(n - 1) = s * (v.tail(n - 1) - v.segment(1, n - 1));
  } else {
    out.tail(n) = s * v.tail(n);
  }
}

/// Maps user coordinates to the canonical chain: sin/cos of every joint angle ψ_i.
/// Absolute angles: ψ_1 = φ_ref + s θ_1, ψ_i = s(θ_i − θ_{i−1}); relative: ψ_i = s θ_i (i ≥ 2),
/// i.e. ψ = ψ_ref + T q with T of to_joint_rates.
template <typename Scalar, int N, typename DQ>
void joint_angles(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                  const Eigen::MatrixBase<DQ>& q) {
  const int n = model.links();
  detail::require_vector("q", q, n + 1);
  to_joint_rates(model, q, data.work);
  detail::sin_cos_quarter(data.work(1), model.quarter(), data.sin_psi(1), data.cos_psi(1));
  for (int i = 2; i <= n; ++i) detail::sin_cos(data.work(i), data.sin_psi(i), data.cos_psi(i));
}

/// v = T⁻¹ ψ̇: absolute θ̇_i = s Σ_{k≤i} ψ̇_k; relative θ̇_i = s ψ̇_i. In place.
template <typename Scalar, int N, typename D>
void from_joint_rates(const Model<Scalar, N>& model, Eigen::MatrixBase<D>& x) {
  const int n = model.links();
  const Scalar& s = model.sign();
  for (int i = 2; i <= n && model.uses_absolute_angles(); ++i) x(i) += x(i - 1);
  for (int i = 1; i <= n; ++i) x(i) *= s;
}

/// y ← Tᵀ y for a joint-space force y (absolute: y_j ← s(y_j − y_{j+1}), y_n ← s y_n). In place.
template <typename Scalar, int N, typename D>
void forces_to_user(const Model<Scalar, N>& model, Eigen::MatrixBase<D>& y) {
  const int n = model.links();
  for (int j = 1; j < n && model.uses_absolute_angles(); ++j) y(j) -= y(j + 1);
  for (int j = 1; j <= n; ++j) y(j) *= model.sign();
}

/// M ← Tᵀ M T (columns, then rows, as forces_to_user). In place.
template <typename Scalar, int N, typename D>
void inertia_to_user(const Model<Scalar, N>& model, Eigen::MatrixBase<D>& M) {
  const int n = model.links();
  for (int j = 1; j < n && model.uses_absolute_angles(); ++j) {
    M.col(j) -= M.col(j + 1);
  }
  for (int j = 1; j < n && model.uses_absolute_angles(); ++j) {
    M.row(j) -= M.row(j + 1);
  }
  M.col(0).tail(n) *= model.sign();
  M.row(0).tail(n) *= model.sign();
  // Column-then-row differences round differently in (i, j) and (j, i): mirror the lower half.
  for (int j = 1; j <= n && model.uses_absolute_angles(); ++j)
    for (int i = 0; i < j; ++i) M(i, j) = M(j, i);
}

/// Absolute link angles φ_i (clockwise from up) of user coordinates q into data.phi:
/// absolute angles φ_i = φ_ref + s θ_i; relative φ_i = φ_{i−1} + s θ_i, φ_0 = φ_ref.
template <typename Scalar, int N, typename DQ>
const typename Data<Scalar, N>::VectorN& absolute_angles(const Model<Scalar, N>& model,
                                                         Data<Scalar, N>& data,
                                                         const Eigen::MatrixBase<DQ>& q) {
  const int n = model.links();
  detail::require_vector("q", q, n + 1);
  const Scalar ref = Scalar(EIGEN_PI / 2) * Scalar(model.quarter());
  for (int i = 1; i <= n; ++i) {
    const Scalar base = (model.uses_absolute_angles() || i == 1) ? ref : Scalar(data.phi(i - 2));
    data.phi(i - 1) = base + model.sign() * q(i);
  }
  return data.phi;
}

namespace detail {

/// s_i = sin(a_i + k·π/2), c_i = cos(a_i + k·π/2) for i < count: two lanes at a time for
/// double, one by one otherwise. True (every argument is in range; see the Lanes overload).
template <typename Scalar>
IPEND_ALWAYS_INLINE bool sin_cos_n(const Scalar* a, int count, int k, Scalar* s, Scalar* c) {
  if constexpr (std::is_same_v<Scalar, double>) {
    sin_cos_double_array(a, count, k, s, c);
  } else {
    for (int i = 0; i < count; ++i) sin_cos_quarter(a[i], k, s[i], c[i]);
  }
  return true;
}

/// sin and cos of every link's absolute angle into data.sin_phi/cos_phi (index i = link i):
/// φ_i = φ_ref + s θ_i (absolute angles) or φ_ref + s Σ_{k≤i} θ_k (relative), the quarter turn
/// φ_ref exact. data.work(1..n) holds φ_i − φ_ref.
template <typename Scalar, int N, typename DQ>
IPEND_ALWAYS_INLINE void link_directions(const Model<Scalar, N>& model, Data<Scalar, N>& data,
                                         const Eigen::MatrixBase<DQ>& q) {
  const int n = N == Eigen::Dynamic ? model.links() : N;
  const Scalar& sgn = model.sign();
  Scalar theta_sum(0);
  for (int i = 1; i <= n; ++i) {
    if (model.uses_absolute_angles()) {
      data.work(i) = sgn * q(i);
    } else {
      theta_sum += q(i);
      data.work(i) = sgn * theta_sum;
    }
  }
  sin_cos_n(data.work.data() + 1, n, model.quarter(), data.sin_phi.data() + 1,
            data.cos_phi.data() + 1);
}

/// (ẋ, φ̇_1, …, φ̇_n) of user rates v (or accelerations): x unchanged, φ̇_i = s v_i (absolute
/// angles) or s Σ_{k≤i} v_k (relative).
template <typename Scalar, int N, typename DV, typename DOut>
void to_link_rates(const Model<Scalar, N>& model, const Eigen::MatrixBase<DV>& v,
                   Eigen::MatrixBase<DOut>& out) {
  const int n = model.links();
  const Scalar& s = model.sign();
  out(0) = v(0);
  Scalar sum(0);
  for (int i = 1; i <= n; ++i) {
    if (model.uses_absolute_angles()) {
      out(i) = s * v(i);
    } else {
      sum += v(i);
      out(i) = s * sum;
    }
  }
}

/// y ← Eᵀ y for a force conjugate to (x, φ): y_0 unchanged, y_j ← s y_j (absolute angles) or
/// s Σ_{k≥j} y_k (relative). In place.
template <typename Scalar, int N, typename D>
void link_forces_to_user(const Model<Scalar, N>& model, Eigen::MatrixBase<D>& y) {
  const int n = model.links();
  for (int j = n - 1; j >= 1 && !model.uses_absolute_angles(); --j) y(j) += Scalar(y(j + 1));
  for (int j = 1; j <= n; ++j) y(j) *= model.sign();
}

/// Rows y_i of X (i = 1..n), forces conjugate to φ, become the joint torques conjugate to the
/// joint angles ψ (φ_i = Σ_{k≤i} ψ_k): y_i ← Σ_{k≥i} y_k. Row 0 unchanged.
template <typename D>
void link_rows_to_joint_torques(int n, Eigen::MatrixBase<D>& X) {
  for (int i = n - 1; i >= 1; --i) X.row(i) += X.row(i + 1);
}

/// Rows of X, forces conjugate to (x, φ), become user forces: X ← Eᵀ X (link_forces_to_user on
/// every column).
template <typename Scalar, int N>
void rows_to_user_forces(const Model<Scalar, N>& model, typename Data<Scalar, N>::MatrixVR& X) {
  const int n = model.links();
  if (!model.uses_absolute_angles()) link_rows_to_joint_torques(n, X);
  if (model.sign() < Scalar(0)) X.bottomRows(n) = -X.bottomRows(n);
}

}  // namespace detail

/// a wrapped into (−π, π].
template <typename Scalar>
Scalar wrap_angle(Scalar a) {
  using std::floor;
  const Scalar pi = Scalar(EIGEN_PI), two_pi = Scalar(2 * EIGEN_PI);
  a = a - two_pi * floor(a / two_pi);  // [0, 2π)
  if (a > pi) a -= two_pi;
  return a;
}

/// |z − z*|_∞ with every angle entry (positions 1..links of z) wrapped into (−π, π].
template <typename DZ, typename DT>
double wrapped_error_norm(const Eigen::MatrixBase<DZ>& z, const Eigen::MatrixBase<DT>& target,
                          int links) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const double d = z(i) - target(i);
    worst = std::max(worst, std::abs(i >= 1 && i <= links ? wrap_angle(d) : d));
  }
  return worst;
}

}  // namespace ipend
