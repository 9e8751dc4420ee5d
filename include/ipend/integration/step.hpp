// SPDX-License-Identifier: MIT
#pragma once

/// One step of the discrete-time model z⁺ = Φ(z, u; h) that MPC, iLQR/DDP and direct shooting
/// use, z = (q, v), the input u held over the step, and its Jacobians ∂Φ/∂z, ∂Φ/∂u by the
/// chain rule through the stages (docs/DERIVATIVES.md). Eigen only; no allocation after
/// StepData is built.

#include "ipend/core/check.hpp"
#include "ipend/algorithm/derivatives.hpp"
#include "ipend/algorithm/forward_dynamics.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// Workspace and results of rk4_step / semi_implicit_euler_step (and their _derivatives) for
/// one Model: z⁺ in `next`, ∂Φ/∂z in `A`, ∂Φ/∂u in `B` (the _derivatives functions only).
template <typename Scalar_ = double, int N = Eigen::Dynamic>
struct StepData {
  using Scalar = Scalar_;
  static constexpr int NV = Sizes<N>::NV;
  static constexpr int NZ = NV == Eigen::Dynamic ? Eigen::Dynamic : 2 * NV;
  using VectorZ = Eigen::Matrix<Scalar, NZ, 1>;
  using MatrixZ = Eigen::Matrix<Scalar, NZ, NZ>;

  explicit StepData(const Model<Scalar, N>& model) : data(model) {
    const int nz = 2 * model.nv();
    next = B = stage = slope = slope_sum = slope_du = chain_du = VectorZ::Zero(nz);
    A = slope_dz = chain_dz = MatrixZ::Zero(nz, nz);
  }

  Data<Scalar, N> data;  ///< the dynamics' workspace (data.qdd etc. of the last stage)
  VectorZ next;          ///< z⁺ = Φ(z, u; h)
  MatrixZ A;             ///< ∂Φ/∂z, (2n+2)²
  VectorZ B;             ///< ∂Φ/∂u, 2n+2
  // The stage state z_i, its slope k_i = f(z_i, u) and Σ w_i k_i; ∂k_i/∂z, ∂k_i/∂u, and the
  // next stage's ∂k/∂z, ∂k/∂u while they are formed (then swapped in).
  VectorZ stage, slope, slope_sum, slope_du, chain_du;
  MatrixZ slope_dz, chain_dz;
};

namespace detail {

template <typename Scalar, int N, typename DZ>
void require_step(const Model<Scalar, N>& model, const Eigen::MatrixBase<DZ>& z, const Scalar& u,
                  const Scalar& dt) {
  require_vector("z", z, 2 * model.nv());
  require_finite("u", u);
  if (!(value_of(dt) > 0 && std::isfinite(value_of(dt))))
    fail("dt", "must be > 0 and finite, got " + format_number(value_of(dt)));
}

/// k = f(z_i, u) = (v_i, q̈(q_i, v_i, u)) at sd.stage into sd.slope, with data.dqdd_* when
/// `jacobians`.
template <typename Scalar, int N>
void stage_slope(const Model<Scalar, N>& model, StepData<Scalar, N>& sd, const Scalar& u,
                 bool jacobians) {
  const int nv = model.nv();
  if (jacobians)
    forward_dynamics_derivatives(model, sd.data, sd.stage.head(nv), sd.stage.tail(nv), u);
  else
    detail::forward_dynamics_unchecked(model, sd.data, sd.stage.head(nv), sd.stage.tail(nv), u);
  sd.slope.head(nv) = sd.stage.tail(nv);
  sd.slope.tail(nv) = sd.data.qdd;
}

/// One stage of the chain rule, in place: with K = ∂k_{i−1}/∂z (sd.slope_dz), k_u = ∂k_{i−1}/∂u
/// (sd.slope_du) and J = [0 I; Dq Dv] at the stage, column j of ∂k_i/∂z = J (I + c K) is
/// (c K_v,j + e_v,j, c (Dq K_q,j + Dv K_v,j) + J_v,j) (q/v the halves of a column), and
/// ∂k_i/∂u = (c k_u,v, c (Dq k_u,q + Dv k_u,v) + ∂q̈/∂u); then A += w ∂k_i/∂z, B += w ∂k_i/∂u.
/// Plain loops over contiguous rows of Dq, Dv and columns of K: no temporaries.
template <typename Scalar, int N>
void chain_stage(const Model<Scalar, N>& model, StepData<Scalar, N>& sd, const Scalar& c,
                 const Scalar& w) {
  const int nv = model.nv(), nz = 2 * nv;
  const typename Data<Scalar, N>::MatrixVR &Dq = sd.data.dqdd_dq, &Dv = sd.data.dqdd_dv;
  // Column j = nz is ∂/∂u: K's column from slope_du, the new one into chain_du.
  for (int j = 0; j <= nz; ++j) {
    const Scalar* k = j < nz ? &sd.slope_dz(0, j) : sd.slope_du.data();
    Scalar* out = j < nz ? &sd.chain_dz(0, j) : sd.chain_du.data();
    for (int r = 0; r < nv; ++r) out[r] = c * k[nv + r] + (j == nv + r ? Scalar(1) : Scalar(0));
    for (int r = 0; r < nv; ++r) {
      const Scalar* dq = &Dq(r, 0);
      const Scalar* dv = &Dv(r, 0);
      Scalar sum(0);
      for (int m = 0; m < nv; ++m) sum += dq[m] * k[m] + dv[m] * k[nv + m];
      const Scalar own = j < nv ? dq[j] : j < nz ? dv[j - nv] : Scalar(sd.data.dqdd_du(r));
      out[nv + r] = c * sum + own;
    }
  }
  sd.slope_dz.swap(sd.chain_dz);
  sd.slope_du.swap(sd.chain_du);
  sd.A += w * sd.slope_dz;
  sd.B += w * sd.slope_du;
}

/// RK4's stages: z_i = z + c_i h k_{i−1} (c = 0, ½, ½, 1), Σ w_i k_i (w = 1, 2, 2, 1) into
/// sd.slope_sum and, with `jacobians`, Σ w_i ∂k_i/∂z into sd.A and Σ w_i ∂k_i/∂u into sd.B, from
/// ∂k_i/∂z = J_i (I + c_i h ∂k_{i−1}/∂z), ∂k_i/∂u = J_i c_i h ∂k_{i−1}/∂u + (0, ∂q̈/∂u), where
/// J_i = [0 I; ∂q̈/∂q ∂q̈/∂v] at stage i (chain_stage).
template <typename Scalar, int N, typename DZ>
void rk4_stages(const Model<Scalar, N>& model, StepData<Scalar, N>& sd,
                const Eigen::MatrixBase<DZ>& z, const Scalar& u, const Scalar& dt, bool jacobians) {
  const Scalar half = Scalar(0.5) * dt;
  const Scalar c[4] = {Scalar(0), half, half, dt};
  const Scalar w[4] = {Scalar(1), Scalar(2), Scalar(2), Scalar(1)};
  sd.slope_sum.setZero();
  if (jacobians) {
    sd.A.setZero();
    sd.B.setZero();
    sd.slope_dz.setZero();
    sd.slope_du.setZero();
  }
  for (int i = 0; i < 4; ++i) {
    sd.stage = z;
    if (i > 0) sd.stage += c[i] * sd.slope;
    stage_slope(model, sd, u, jacobians);
    sd.slope_sum += w[i] * sd.slope;
    if (jacobians) chain_stage(model, sd, c[i], w[i]);
  }
}

}  // namespace detail

/// Throws InvalidArgument as every step function does before it steps: z with 2(n + 1) entries,
/// all finite ("z[3]: must be finite, got nan"), u finite, dt > 0 and finite.
template <typename Scalar, int N, typename DZ>
void check_step_arguments(const Model<Scalar, N>& model, const Eigen::MatrixBase<DZ>& z,
                          const Scalar& u, const Scalar& dt) {
  detail::require_step(model, z, u, dt);
}

/// One classic Runge–Kutta 4 step of ż = f(z, u) = (v, q̈(q, v, u)) from z over dt, u held:
/// k_1 = f(z), k_2 = f(z + dt/2 k_1), k_3 = f(z + dt/2 k_2), k_4 = f(z + dt k_3),
/// z⁺ = z + dt/6 (k_1 + 2 k_2 + 2 k_3 + k_4) into sd.next (the simulation's rk4 step). Throws
/// InvalidArgument for a z of the wrong size or non-finite, a non-finite u, or dt ≤ 0.
template <typename Scalar, int N, typename DZ>
const typename StepData<Scalar, N>::VectorZ& rk4_step(const Model<Scalar, N>& model,
                                                      StepData<Scalar, N>& sd,
                                                      const Eigen::MatrixBase<DZ>& z,
                                                      const Scalar& u, const Scalar& dt) {
  detail::require_step(model, z, u, dt);
  detail::rk4_stages(model, sd, z, u, dt, false);
  sd.next = z;
  sd.next += (dt / Scalar(6)) * sd.slope_sum;
  return sd.next;
}

/// rk4_step and its Jacobians sd.A = ∂Φ/∂z = I + dt/6 Σ w_i ∂k_i/∂z and
/// sd.B = ∂Φ/∂u = dt/6 Σ w_i ∂k_i/∂u, by the chain rule through the four stages (each stage's
/// Jacobian from forward_dynamics_derivatives). O(n³) for the (2n+2)² products; no allocation.
template <typename Scalar, int N, typename DZ>
const typename StepData<Scalar, N>::VectorZ& rk4_step_derivatives(const Model<Scalar, N>& model,
                                                                  StepData<Scalar, N>& sd,
                                                                  const Eigen::MatrixBase<DZ>& z,
                                                                  const Scalar& u,
                                                                  const Scalar& dt) {
  detail::require_step(model, z, u, dt);
  detail::rk4_stages(model, sd, z, u, dt, true);
  const Scalar h6 = dt / Scalar(6);
  sd.next = z;
  sd.next += h6 * sd.slope_sum;
  sd.A *= h6;
  sd.A.diagonal().array() += Scalar(1);
  sd.B *= h6;
  return sd.next;
}

/// One semi-implicit (symplectic) Euler step: v⁺ = v + dt q̈(q, v, u), q⁺ = q + dt v⁺, into
/// sd.next. Same checks as rk4_step.
template <typename Scalar, int N, typename DZ>
const typename StepData<Scalar, N>::VectorZ& semi_implicit_euler_step(
    const Model<Scalar, N>& model, StepData<Scalar, N>& sd, const Eigen::MatrixBase<DZ>& z,
    const Scalar& u, const Scalar& dt) {
  detail::require_step(model, z, u, dt);
  const int nv = model.nv();
  sd.stage = z;
  detail::stage_slope(model, sd, u, false);
  sd.next.tail(nv) = z.tail(nv) + dt * sd.data.qdd;
  sd.next.head(nv) = z.head(nv) + dt * sd.next.tail(nv);
  return sd.next;
}

/// semi_implicit_euler_step and its Jacobians: ∂v⁺/∂(q, v, u) = (dt ∂q̈/∂q, I + dt ∂q̈/∂v,
/// dt ∂q̈/∂u), ∂q⁺/∂· = (I, 0, 0) + dt ∂v⁺/∂·, into sd.A and sd.B. O(n²); no allocation.
template <typename Scalar, int N, typename DZ>
const typename StepData<Scalar, N>::VectorZ& semi_implicit_euler_step_derivatives(
    const Model<Scalar, N>& model, StepData<Scalar, N>& sd, const Eigen::MatrixBase<DZ>& z,
    const Scalar& u, const Scalar& dt) {
  detail::require_step(model, z, u, dt);
  const int nv = model.nv();
  sd.stage = z;
  detail::stage_slope(model, sd, u, true);
  sd.next.tail(nv) = z.tail(nv) + dt * sd.data.qdd;
  sd.next.head(nv) = z.head(nv) + dt * sd.next.tail(nv);
  sd.A.bottomLeftCorner(nv, nv) = dt * sd.data.dqdd_dq;
  sd.A.bottomRightCorner(nv, nv) = dt * sd.data.dqdd_dv;
  sd.A.bottomRightCorner(nv, nv).diagonal().array() += Scalar(1);
  sd.A.topRows(nv) = dt * sd.A.bottomRows(nv);
  sd.A.topLeftCorner(nv, nv).diagonal().array() += Scalar(1);
  sd.B.tail(nv) = dt * sd.data.dqdd_du;
  sd.B.head(nv) = dt * sd.B.tail(nv);
  return sd.next;
}

}  // namespace ipend
