// SPDX-License-Identifier: MIT
#pragma once

/// One step of the discrete-time model z⁺ = Φ(z, u; h) that MPC, iLQR/DDP and direct shooting
/// use, z = (q, v), the input u held over the step, and its Jacobians ∂Φ/∂z, ∂Φ/∂u by the
/// chain rule through the stages (docs/DERIVATIVES.md). Eigen only; no allocation after
/// StepData is built.

#include "check.hpp"
#include "derivatives.hpp"
#include "forward_dynamics.hpp"
#include "model.hpp"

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
  // stage's chain factors I + c_i h ∂k_{i−1}/∂z, c_i h ∂k_{i−1}/∂u.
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

/// RK4's stages: z_i = z + c_i h k_{i−1} (c = 0, ½, ½, 1), Σ w_i k_i (w = 1, 2, 2, 1) into
/// sd.slope_sum and, with `jacobians`, Σ w_i ∂k_i/∂z into sd.A and Σ w_i ∂k_i/∂u into sd.B, from
/// ∂k_i/∂z = J_i (I + c_i h ∂k_{i−1}/∂z), ∂k_i/∂u = J_i c_i h ∂k_{i−1}/∂u + (0, ∂q̈/∂u), where
/// J_i = [0 I; ∂q̈/∂q ∂q̈/∂v] at stage i. Coefficient-wise products: no GEMM blocks on the heap.
template <typename Scalar, int N, typename DZ>
void rk4_stages(const Model<Scalar, N>& model, StepData<Scalar, N>& sd,
                const Eigen::MatrixBase<DZ>& z, const Scalar& u, const Scalar& dt, bool jacobians) {
  const int nv = model.nv();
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
    if (!jacobians) continue;
    const typename Data<Scalar, N>::MatrixVR &Dq = sd.data.dqdd_dq, &Dv = sd.data.dqdd_dv;
    sd.chain_dz = c[i] * sd.slope_dz;
    sd.chain_dz.diagonal().array() += Scalar(1);
    sd.chain_du = c[i] * sd.slope_du;
    sd.slope_dz.topRows(nv) = sd.chain_dz.bottomRows(nv);
    sd.slope_dz.bottomRows(nv) = Dq.lazyProduct(sd.chain_dz.topRows(nv));
    sd.slope_dz.bottomRows(nv) += Dv.lazyProduct(sd.chain_dz.bottomRows(nv));
    sd.slope_du.head(nv) = sd.chain_du.tail(nv);
    sd.slope_du.tail(nv) = sd.data.dqdd_du;
    sd.slope_du.tail(nv) += Dq.lazyProduct(sd.chain_du.head(nv));
    sd.slope_du.tail(nv) += Dv.lazyProduct(sd.chain_du.tail(nv));
    sd.A += w[i] * sd.slope_dz;
    sd.B += w[i] * sd.slope_du;
  }
}

}  // namespace detail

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
