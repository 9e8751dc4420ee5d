// SPDX-License-Identifier: MIT
#pragma once

/// M(q) and h(q, v) from the Lagrangian written out in absolute angles φ (docs/MODEL.md §2 mapped to
/// the top reference, clockwise), a few flops per entry instead of the spatial algebra of the
/// textbook CRBA and RNEA (crba.hpp, rnea.hpp), which stay as the readable references the tests
/// compare against. With m = m0 + Σ m_i and β_j, α_j of Model::beta/alpha:
///   T = ½ m ẋ² + Σ_j β_j cos φ_j ẋ φ̇_j + ½ Σ_jk α_jk cos(φ_j − φ_k) φ̇_j φ̇_k,
///   V = g Σ_j β_j cos φ_j,   α_jj = α_j,  α_jk = L_min(j,k) β_max(j,k) (j ≠ k),
/// so that in (x, φ):  M_00 = m, M_0j = β_j cos φ_j, M_jk = α_jk cos(φ_j − φ_k),
///   h_0 = −Σ_j β_j sin φ_j φ̇_j² + δ_0 ẋ,
///   h_j = Σ_{k≠j} α_jk sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j + ∂D/∂φ̇_j.
/// The user's coordinates are q = (x, θ) with (x, φ) = (x, φ_ref + s E θ), E = I (absolute
/// angles) or the lower triangle of ones (relative), so M_q = Eᵀ M_φ E and h_q = Eᵀ h_φ (the
/// frame's s only turns the signs of the cart coupling).

#include "ipend/model/coordinates.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/model/model.hpp"

namespace ipend {
namespace detail {

/// β_j (cos φ_j, sin φ_j) and L_j (cos φ_j, sin φ_j) into data.products, after link_directions.
template <typename Scalar, int N>
void link_products(const Model<Scalar, N>& model, Data<Scalar, N>& data) {
  typename Data<Scalar, N>::LinkProducts& p = data.products;
  for (int j = 1; j <= model.links(); ++j) {
    p.beta_cos(j) = model.beta()(j) * data.cos_phi(j);
    p.beta_sin(j) = model.beta()(j) * data.sin_phi(j);
    p.length_cos(j) = model.length()(j) * data.cos_phi(j);
    p.length_sin(j) = model.length()(j) * data.sin_phi(j);
  }
}

}  // namespace detail

/// Joint-space inertia matrix M(q) in user coordinates, all entries filled and exactly
/// symmetric (the simplified model's row 0 is (m0 + Σm, 0, …, 0), docs/MODEL.md §5), in O(n²) with a
/// few flops per entry. Same result as crba (tests/test_mass_matrix.cpp), 3–6× faster.
///  - Absolute angles: M_00 = m, M_j0 = s β_j cos φ_j, M_jj = α_j, and for k < j
///    M_jk = L_k β_j cos(φ_j − φ_k) = (L_k cos φ_k) (β_j cos φ_j) + (L_k sin φ_k) (β_j sin φ_j).
///  - Relative angles (joint angles ψ = s θ): with the pivots p_j, the first moment of the
///    links j..n about p_j, h̄_j = Σ_{a≥j} β_a e_a = β_j e_j + h̄_{j+1} (e_j = (sin φ_j, cos φ_j)),
///    and their inertia about p_j,
///    Ī_j = α_j + Ī_{j+1} + 2 L_j e_j·h̄_{j+1}: M_j0 = s h̄_j,y, M_jj = Ī_j and for k < j
///    M_jk = Ī_j + (p_j − p_k)·h̄_j (the CRBA's composite inertias in world-aligned axes),
///    computed as (Ī_j + p_j·h̄_j) − p_k·h̄_j: two products per entry.
template <typename Scalar, int N, typename DQ>
const typename Data<Scalar, N>::MatrixV& mass_matrix(const Model<Scalar, N>& model,
                                                     Data<Scalar, N>& data,
                                                     const Eigen::MatrixBase<DQ>& q) {
  detail::require_vector("q", q, model.nv());
  detail::link_directions(model, data, q);
  const int n = model.links();
  const Scalar& s = model.sign();
  typename Data<Scalar, N>::MatrixV& M = data.M;
  // Column k below the diagonal is computed (contiguous) and stored into row k as well, so M is
  // symmetric to the bit without a mirroring pass.
  M(0, 0) = model.total_mass();
  Scalar* IPEND_RESTRICT Mt = M.data();
  const Eigen::Index ld = M.outerStride();
  if (model.uses_absolute_angles()) {
    detail::link_products(model, data);
    const typename Data<Scalar, N>::LinkProducts& p = data.products;
    const Scalar *bc = p.beta_cos.data(), *bs = p.beta_sin.data(), *lc = p.length_cos.data(),
                 *ls = p.length_sin.data();
    for (int k = 1; k <= n; ++k) {
      Scalar* IPEND_RESTRICT Mk = &M(0, k);
      Mk[0] = M(k, 0) = s * bc[k];
      Mk[k] = model.alpha()(k);
      for (int j = k + 1; j <= n; ++j)
        Mk[j] = Mt[j * ld + k] = spatial::ab_plus_cd(lc[k], bc[j], ls[k], bs[j]);
    }
  } else {
    typename Data<Scalar, N>::LinkVectors &hbar = data.subtree_first_moment,
                                          &p = data.pivot_offsets;
    typename Data<Scalar, N>::VectorV& Ibar = data.subtree_inertia;
    p(1, 0) = p(1, 1) = Scalar(0);
    for (int j = 1; j < n; ++j) {
      p(j + 1, 0) = p(j, 0) + Scalar(model.length()(j) * data.sin_phi(j));
      p(j + 1, 1) = p(j, 1) + Scalar(model.length()(j) * data.cos_phi(j));
    }
    hbar(n, 0) = model.beta()(n) * data.sin_phi(n);
    hbar(n, 1) = model.beta()(n) * data.cos_phi(n);
    Ibar(n) = model.alpha()(n);
    for (int j = n - 1; j >= 1; --j) {
      const Scalar e_dot_h =
          spatial::ab_plus_cd(data.sin_phi(j), hbar(j + 1, 0), data.cos_phi(j), hbar(j + 1, 1));
      hbar(j, 0) = hbar(j + 1, 0) + Scalar(model.beta()(j) * data.sin_phi(j));
      hbar(j, 1) = hbar(j + 1, 1) + Scalar(model.beta()(j) * data.cos_phi(j));
      Ibar(j) = (model.alpha()(j) + Ibar(j + 1)) + Scalar(Scalar(2) * model.length()(j) * e_dot_h);
    }
    // M_jk = Ī_a + (p_a − p_b)·h̄_a = K_a − p_b·h̄_a with a = max(j, k), b = min(j, k) and
    // K_a = Ī_a + p_a·h̄_a (in Ibar's place from here on).
    const Scalar *px = &p(0, 0), *py = &p(0, 1), *hx = &hbar(0, 0), *hy = &hbar(0, 1);
    for (int k = 1; k <= n; ++k) {
      M(k, 0) = s * hy[k];
      M(k, k) = Ibar(k);
      Ibar(k) += spatial::ab_plus_cd(px[k], hx[k], py[k], hy[k]);
    }
    const Scalar* K = Ibar.data();
    for (int k = 1; k <= n; ++k) {
      Scalar* IPEND_RESTRICT Mk = &M(0, k);
      Mk[0] = M(k, 0);
      for (int j = k + 1; j <= n; ++j)
        Mk[j] = Mt[j * ld + k] = K[j] - spatial::ab_plus_cd(px[k], hx[j], py[k], hy[j]);
    }
  }
  if (model.simplified()) M.row(0).tail(n).setZero();
  return M;
}

/// Bias forces h(q, v) = C(q, v) v + g(q) + ∂D/∂v in user coordinates (Coriolis, centrifugal,
/// gravity, friction; in the simplified model h_0 = 0 and there is no friction), in O(n): with
/// w_k = φ̇_k², the sums of h_j over k < j and k > j split into prefix and suffix sums,
///   h_j = β_j (sin φ_j A_j − cos φ_j B_j) + L_j (sin φ_j C_j − cos φ_j D_j) − g β_j sin φ_j
///         + ∂D/∂φ̇_j,
///   A_j, B_j = Σ_{k<j} L_k (cos φ_k, sin φ_k) w_k,  C_j, D_j = Σ_{k>j} β_k (cos φ_k, sin φ_k) w_k,
/// ∂D/∂φ̇_j = δ_j ω_j − δ_{j+1} ω_{j+1} (relative friction, ω_j = φ̇_j − φ̇_{j−1}) or δ_j φ̇_j
/// (absolute); then h_q = Eᵀ h_φ. Same result as bias_forces_rnea (tests/test_mass_matrix.cpp).
template <typename Scalar, int N, typename DQ, typename DV>
const typename Data<Scalar, N>::VectorV& bias_forces(const Model<Scalar, N>& model,
                                                     Data<Scalar, N>& data,
                                                     const Eigen::MatrixBase<DQ>& q,
                                                     const Eigen::MatrixBase<DV>& v) {
  detail::require_vector("q", q, model.nv());
  detail::require_vector("v", v, model.nv());
  detail::link_directions(model, data, q);
  detail::link_products(model, data);
  detail::to_link_rates(model, v, data.phi_rate);
  const int n = model.links();
  const typename Data<Scalar, N>::LinkProducts& p = data.products;
  const typename Data<Scalar, N>::VectorV& w = data.phi_rate;
  typename Data<Scalar, N>::VectorV& h = data.h;
  const bool absolute_friction = model.absolute_friction();
  // Outward: the k < j sums, gravity and friction.
  Scalar A(0), B(0), hx(0);
  for (int j = 1; j <= n; ++j) {
    const Scalar wj = w(j) * w(j);
    // ∂D/∂φ̇_j (friction.hpp's law Q at the joint rates ω): Q_j(φ̇_j) for absolute friction;
    // Q_j(ω_j) − Q_{j+1}(ω_{j+1}) for relative friction, ω_j = φ̇_j − φ̇_{j−1}.
    Scalar friction;
    if (absolute_friction) {
      friction = friction_force(model, j, Scalar(w(j)));
    } else {
      const Scalar omega = j == 1 ? Scalar(w(1)) : Scalar(w(j) - w(j - 1));
      friction = friction_force(model, j, omega);
      if (j < n) friction -= friction_force(model, j + 1, Scalar(w(j + 1) - w(j)));
    }
    const Scalar gravity = model.gravity() * p.beta_sin(j);
    h(j) = (spatial::ab_minus_cd(p.beta_sin(j), A, p.beta_cos(j), B) - gravity) + friction;
    A += Scalar(p.length_cos(j) * wj);
    B += Scalar(p.length_sin(j) * wj);
    hx -= Scalar(p.beta_sin(j) * wj);
  }
  // Inward: the k > j sums.
  Scalar C(0), D(0);
  for (int j = n; j >= 1; --j) {
    h(j) += spatial::ab_minus_cd(p.length_sin(j), C, p.length_cos(j), D);
    const Scalar wj = w(j) * w(j);
    C += Scalar(p.beta_cos(j) * wj);
    D += Scalar(p.beta_sin(j) * wj);
  }
  h(0) = model.simplified() ? Scalar(0) : Scalar(hx + friction_force(model, 0, Scalar(w(0))));
  detail::link_forces_to_user(model, h);
  return h;
}

}  // namespace ipend
