// SPDX-License-Identifier: MIT
#pragma once

/// Point-to-point motions of the cart pendulum (the swing-up: hanging at rest → upright at rest)
/// by trajectory optimization on the RK4 step z_{k+1} = Φ(z_k, u_k; dt), and the plan that
/// executes them: nominal states z*_k, inputs u*_k and time-varying LQR gains K_k, then the LQR
/// hold at the target (docs/SWINGUP.md). Eigen only.
///
/// The optimizer is control-limited iLQR (Tassa, Mansard & Todorov, ICRA 2014; for one input the
/// box QP of the backward pass is a clamp) inside an augmented Lagrangian for the track limit
/// |x_k| ≤ x_max and the final state z_N = z_target (the ALTRO scheme of Howell, Jackson &
/// Manchester, IROS 2019). The Jacobians of Φ are analytic (rk4_step_derivatives).

#include <algorithm>
#include <cctype>
#include <complex>
#include <cmath>
#include <atomic>
#include <cstdlib>
#include <exception>
#include <functional>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Dense>

#include "ipend/core/check.hpp"
#include "ipend/control/lqr.hpp"
#include "ipend/control/plan.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"
#include "ipend/integration/step.hpp"

namespace ipend {

/// No trajectory meets the problem's conditions (what() gives the best final-state error).
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Move from z_initial to z_target in t_final = N dt under |u_k| ≤ u_max and |x_k| ≤ x_max.
struct TrajectoryProblem {
  Eigen::VectorXd z_initial;  ///< z_0 = (q, v), the model's coordinates
  Eigen::VectorXd z_target;   ///< z_N wanted (a rest equilibrium for a swing-up)
  double u_target = 0.0;      ///< the input that holds z_target (0 at a rest equilibrium)
  double t_final = 0.0;       ///< T [s]: a whole number N of samples dt
  double dt = 0.0;            ///< sample time [s]: u is held over [t_k, t_k + dt)
  double u_max = std::numeric_limits<double>::infinity();  ///< input bound (N or m/s²), ≤ 1e150
  double x_max = std::numeric_limits<double>::infinity();  ///< track half-length [m]
};

/// Cost, margins and solver settings. The cost is, with e_k = z_k − z_target,
///   J = Σ_{k<N} dt [½ e_kᵀ Q e_k + ½ r ((u_k − u_target)/u_max)²],  Q = diag(state_weights),
/// and the conditions z_N = z_target, |x_k| ≤ (1 − margin) x_max, |u_k| ≤ (1 − margin) u_max
/// (the margin leaves the feedback room to act within the true limits).
struct TrajectoryOptions {
  Eigen::VectorXd state_weights;  ///< diag Q, 2n+2 entries ≥ 0; empty: 0 (minimum effort)
  double input_weight = 1.0;      ///< r > 0, on the input normalized by u_max
  double margin = 0.1;            ///< in [0, 1): fraction of u_max and x_max kept for feedback
  int max_iterations = 2000;      ///< iLQR iterations in all (backward + forward passes)
  int max_outer_iterations = 40;  ///< multiplier updates of the augmented Lagrangian
  double tolerance = 1e-6;        ///< on |z_N − z_target|_∞ and the track violation
  double penalty = 10.0;          ///< initial penalty μ of the augmented Lagrangian
  double penalty_factor = 10.0;   ///< μ ← min(φ μ, penalty_max) while not feasible
  double penalty_max = 1e10;
  Eigen::VectorXd initial_inputs;  ///< warm start u_0..u_{N−1}; empty: all u_target
  /// The running cost's reference: e_k = z_k − ref_k instead of z_k − z_target (2n+2 × N+1,
  /// angle entries unwrapped); empty: z_target. The final condition stays z_N = z_target. A
  /// guess of the multi-start tracks an interpolated state path this way for its first stage.
  Eigen::MatrixXd state_reference;
  /// Feedback along the plan (TVLQR) and at the hold: per-second weights, diag Q_fb
  /// (empty: 10 on x, 100 on every angle, 1 on the rates) and r_fb.
  Eigen::VectorXd feedback_state_weights;
  double feedback_input_weight = 0.1;
  /// plan_trajectory's search: true (the default) runs the multi-start (plan_trajectory's brief)
  /// and keeps the least-effort converged motion; false: one run from initial_inputs.
  bool multi_start = true;
  int threads = 0;  ///< threads of the multi-start's starts; 0: every hardware thread
  /// Called before every iLQR iteration with the iterations so far; false stops the run
  /// (unconverged). The multi-start's iteration budget.
  std::function<bool(int iterations)> keep_going;
};

/// The RK4 step Φ(z, u; dt) and its analytic Jacobians, as the optimizer uses them. Any type
/// with this interface can replace it (e.g. one built on automatic differentiation): NZ, the
/// VectorZ/MatrixZ types, state_size(), dt(), step(z, u, next) and step_derivatives(z, u, next,
/// A, B).
template <int N = Eigen::Dynamic>
class Rk4Discretization {
 public:
  static constexpr int NZ = StepData<double, N>::NZ;
  using VectorZ = Eigen::Matrix<double, NZ, 1>;
  using MatrixZ = Eigen::Matrix<double, NZ, NZ>;

  Rk4Discretization(const Model<double, N>& model, double dt)
      : model_(model), step_(model), dt_(dt) {}
  int state_size() const { return 2 * model_.nv(); }
  double dt() const { return dt_; }
  /// next = Φ(z, u).
  template <typename DZ>
  void step(const Eigen::MatrixBase<DZ>& z, double u, VectorZ& next) {
    next = rk4_step(model_, step_, z, u, dt_);
  }
  /// next = Φ(z, u), A = ∂Φ/∂z, B = ∂Φ/∂u.
  template <typename DZ>
  void step_derivatives(const Eigen::MatrixBase<DZ>& z, double u, VectorZ& next, MatrixZ& A,
                        VectorZ& B) {
    next = rk4_step_derivatives(model_, step_, z, u, dt_);
    A = step_.A;
    B = step_.B;
  }

 private:
  const Model<double, N>& model_;
  StepData<double, N> step_;
  double dt_;
};

namespace detail {

/// The number of samples N = T/dt; throws unless T, dt > 0 and T is a whole multiple of dt.
inline int sample_count(double t_final, double dt) {
  if (!(std::isfinite(dt) && dt > 0))
    fail("dt", "must be > 0 and finite, got " + format_number(dt));
  if (!(std::isfinite(t_final) && t_final > 0))
    fail("t_final", "must be > 0 and finite, got " + format_number(t_final));
  const double count = std::round(t_final / dt);
  if (count < 1 || std::abs(count * dt - t_final) > 1e-9 * t_final)
    fail("t_final", "must be a whole number of samples dt = " + format_number(dt) + ", got " +
                        format_number(t_final));
  if (count > 1e7)
    fail("t_final", "gives more than 1e7 samples of dt, got " + format_number(t_final));
  return static_cast<int>(count);
}

/// The rows of a plan's hold of `hold` seconds at sample time dt: round(hold / dt), at least one.
/// Throws InvalidArgument naming `hold` for hold < 0, not finite, or more than 1e7 rows.
inline long hold_rows(double hold, double dt) {
  if (!(hold >= 0) || !std::isfinite(hold))
    fail("hold", "must be >= 0 and finite, got " + format_number(hold));
  if (!(dt > 0)) return 1;  // a bad dt is sample_count's to name
  const double rows = hold / dt;
  if (!(rows <= 1e7))
    fail("hold", "gives more than 1e7 rows of the sample time " + format_number(dt) + ", got " +
                     format_number(hold));
  return std::max(1L, std::lround(rows));
}

inline void check_problem(const TrajectoryProblem& p, int nz, const TrajectoryOptions& o) {
  require_vector("z_initial", p.z_initial, nz);
  require_vector("z_target", p.z_target, nz);
  require_finite("u_target", p.u_target);
  sample_count(p.t_final, p.dt);
  if (!(p.u_max > 0) || std::isnan(p.u_max))
    fail("u_max", "must be > 0, got " + format_number(p.u_max));
  // The input weight is r / u_max²: past 1e150 it would underflow to 0 and the effort vanish.
  if (std::isfinite(p.u_max) && !(p.u_max <= 1e150))
    fail("u_max", "must be at most 1e150, got " + format_number(p.u_max));
  if (!(p.x_max > 0) || std::isnan(p.x_max))
    fail("x_max", "must be > 0, got " + format_number(p.x_max));
  if (!(o.margin >= 0 && o.margin < 1))
    fail("margin", "must be in [0, 1), got " + format_number(o.margin));
  const double x_lim = (1 - o.margin) * p.x_max, u_lim = (1 - o.margin) * p.u_max;
  if (std::abs(p.z_initial(0)) > x_lim)
    fail("z_initial[0]", "|x| must be <= (1 - margin) x_max = " + format_number(x_lim) + ", got " +
                             format_number(p.z_initial(0)));
  if (std::abs(p.z_target(0)) > x_lim)
    fail("z_target[0]", "|x| must be <= (1 - margin) x_max = " + format_number(x_lim) + ", got " +
                            format_number(p.z_target(0)));
  if (std::abs(p.u_target) > u_lim)
    fail("u_target", "|u| must be <= (1 - margin) u_max = " + format_number(u_lim) + ", got " +
                         format_number(p.u_target));
  if (o.state_weights.size() != 0) {
    require_vector("state_weights", o.state_weights, nz);
    for (Eigen::Index i = 0; i < nz; ++i)
      if (o.state_weights(i) < 0)
        fail("state_weights[" + std::to_string(i) + "]",
             "must be >= 0, got " + format_number(o.state_weights(i)));
  }
  if (!(o.input_weight > 0) || !std::isfinite(o.input_weight))
    fail("input_weight", "must be > 0, got " + format_number(o.input_weight));
  if (o.max_iterations < 1)
    fail("max_iterations", "must be >= 1, got " + std::to_string(o.max_iterations));
  if (o.max_outer_iterations < 1)
    fail("max_outer_iterations", "must be >= 1, got " + std::to_string(o.max_outer_iterations));
  if (!(o.tolerance > 0)) fail("tolerance", "must be > 0, got " + format_number(o.tolerance));
  if (!(o.penalty > 0) || !(o.penalty_factor > 1) || !(o.penalty_max >= o.penalty))
    fail("penalty", "needs penalty > 0, penalty_factor > 1, penalty_max >= penalty, got " +
                        format_number(o.penalty) + ", " + format_number(o.penalty_factor) + ", " +
                        format_number(o.penalty_max));
  if (o.initial_inputs.size() != 0)
    require_vector("initial_inputs", o.initial_inputs, sample_count(p.t_final, p.dt));
  if (o.state_reference.size() != 0) {
    const int n = sample_count(p.t_final, p.dt);
    if (o.state_reference.rows() != nz || o.state_reference.cols() != n + 1)
      fail("state_reference", "expected " + std::to_string(nz) + " x " + std::to_string(n + 1) +
                                  " (states by samples 0..N), got " +
                                  std::to_string(o.state_reference.rows()) + " x " +
                                  std::to_string(o.state_reference.cols()));
    if (!o.state_reference.allFinite()) fail("state_reference", "every entry must be finite");
  }
}

/// The augmented Lagrangian problem that one iLQR run minimizes: J plus, per sample k ≥ 1, the
/// track terms λ c + ½ I_μ c² of c = ±x_k − x_lim ≤ 0 (I_μ = μ when c > 0 or λ > 0, else 0), and
/// at k = N the terms νᵀ e + ½ μ |e|² of the final-state condition e = z_N − z_target = 0.
template <int NZ>
struct AugmentedLagrangian {
  using VectorZ = Eigen::Matrix<double, NZ, 1>;
  using StateSequence = Eigen::Matrix<double, NZ, Eigen::Dynamic>;
  VectorZ Q;           ///< running state weights
  double r = 0.0;      ///< input weight r / u_max²
  double x_lim = 0.0;  ///< (1 − margin) x_max
  double u_target = 0.0;
  VectorZ target;
  double mu = 0.0;
  Eigen::VectorXd lambda_upper, lambda_lower;  ///< per sample, x ≤ x_lim and −x ≤ x_lim
  VectorZ nu;                                  ///< final state
  const Eigen::MatrixXd* reference = nullptr;  ///< the running cost's ref_k; null: target

  /// The running cost's reference entry i at sample k.
  double ref(Eigen::Index i, Eigen::Index k) const {
    return reference ? (*reference)(i, k) : target(i);
  }
  /// The objective J alone (no constraint terms).
  double objective(const StateSequence& z, const Eigen::VectorXd& u, double dt) const {
    double J = 0.0;
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      double running = r * (u(k) - u_target) * (u(k) - u_target);
      for (Eigen::Index i = 0; i < z.rows(); ++i)
        running += Q(i) * (z(i, k) - ref(i, k)) * (z(i, k) - ref(i, k));
      J += 0.5 * dt * running;
    }
    return J;
  }
  /// J plus the constraint terms.
  double total(const StateSequence& z, const Eigen::VectorXd& u, double dt) const {
    double L = objective(z, u, dt);
    const Eigen::Index n = u.size();
    for (Eigen::Index k = 1; k <= n; ++k) {
      L += track_term(lambda_upper(k), z(0, k) - x_lim);
      L += track_term(lambda_lower(k), -z(0, k) - x_lim);
    }
    for (Eigen::Index i = 0; i < z.rows(); ++i) {
      const double e = z(i, n) - target(i);
      L += nu(i) * e + 0.5 * mu * e * e;
    }
    return L;
  }
  /// Zero while inactive (c ≤ 0 and λ = 0), so an infinite track (c = −∞) costs nothing.
  double track_term(double lambda, double c) const {
    if (!(c > 0 || lambda > 0)) return 0.0;
    return lambda * c + 0.5 * mu * c * c;
  }
  /// d/dc and d²/dc² of track_term.
  void track_derivatives(double lambda, double c, double& g, double& H) const {
    g = H = 0.0;
    if (!(c > 0 || lambda > 0)) return;
    g = lambda + mu * c;
    H = mu;
  }
  /// Adds the track terms of sample k to the gradient and Hessian (entry x) of a state.
  template <typename G, typename H>
  void add_track(const StateSequence& z, Eigen::Index k, G& g, H& h) const {
    double g1 = 0, h1 = 0, g2 = 0, h2 = 0;
    track_derivatives(lambda_upper(k), z(0, k) - x_lim, g1, h1);
    track_derivatives(lambda_lower(k), -z(0, k) - x_lim, g2, h2);
    g(0) += g1 - g2;
    h(0, 0) += h1 + h2;
  }
};

}  // namespace detail

/// Minimizes the cost of TrajectoryOptions over u_0..u_{N−1} subject to z_{k+1} = Φ(z_k, u_k),
/// the input and track bounds and z_N = z_target (see the file's brief for the method).
///
/// Each iLQR iteration: a backward pass with V_zz regularized by ρ (Q̃_uu = Q_uu + ρ BᵀB,
/// Q̃_uz = Q_uz + ρ BᵀA), feed-forward k = −Q_u/Q̃_uu clamped so that u + k stays within the
/// bound (then K = 0: a saturated input has no feedback), else K = −Q̃_uz/Q̃_uu; a forward pass
/// u = clamp(ū + α k + K (z − z̄)) for α = 1, ½, … 2⁻¹⁰ accepted when the decrease is at least
/// 10⁻⁴ of the one predicted, α k Q_u + ½ α² k² Q_uu. ρ ×10 on a failed pass, ÷10 on success.
/// An iLQR run ends when the relative decrease of its objective falls below 10⁻⁵ (or ρ exceeds
/// 10¹⁰: about 18 failed passes in a row); then the multipliers are updated (λ ← max(0, λ + μ c), ν
/// ← ν + μ e) and μ grows ×penalty_factor. Converged when z_N is within `tolerance` of z_target and
/// the track is kept to `tolerance`. Throws InvalidArgument on a bad problem or options; returns
/// converged = false when it runs out of iterations.
template <typename Discretization>
TrajectoryResult optimize_trajectory(Discretization& step, int links, const TrajectoryProblem& p,
                                     const TrajectoryOptions& o = {}) {
  constexpr int NZ = Discretization::NZ;
  using VectorZ = typename Discretization::VectorZ;
  using MatrixZ = typename Discretization::MatrixZ;
  using StateSequence = Eigen::Matrix<double, NZ, Eigen::Dynamic>;
  using RowZ = Eigen::Matrix<double, 1, NZ>;
  const int nz = step.state_size();
  detail::check_problem(p, nz, o);
  if (!(std::abs(step.dt() - p.dt) <= 1e-12 * p.dt))
    detail::fail("dt", "the discretization's step " + format_number(step.dt()) +
                           " differs from the problem's " + format_number(p.dt));
  const int n = detail::sample_count(p.t_final, p.dt);
  const double dt = p.dt, u_lim = (1 - o.margin) * p.u_max;

  detail::AugmentedLagrangian<NZ> al;
  al.Q = o.state_weights.size() ? VectorZ(o.state_weights) : VectorZ(VectorZ::Zero(nz));
  al.r = o.input_weight / (std::isfinite(p.u_max) ? p.u_max * p.u_max : 1.0);
  al.x_lim = (1 - o.margin) * p.x_max;
  al.u_target = p.u_target;
  al.target = p.z_target;
  al.mu = o.penalty;
  al.lambda_upper = al.lambda_lower = Eigen::VectorXd::Zero(n + 1);
  al.nu = VectorZ::Zero(nz);
  if (o.state_reference.size()) al.reference = &o.state_reference;

  StateSequence z(nz, n + 1), z_new(nz, n + 1);
  Eigen::VectorXd u =
      o.initial_inputs.size() ? o.initial_inputs : Eigen::VectorXd::Constant(n, p.u_target);
  for (int k = 0; k < n; ++k) u(k) = std::clamp(u(k), -u_lim, u_lim);
  Eigen::VectorXd u_new(n), kff(n);
  std::vector<MatrixZ> A(static_cast<std::size_t>(n), MatrixZ::Zero(nz, nz));
  std::vector<VectorZ> B(static_cast<std::size_t>(n), VectorZ::Zero(nz));
  std::vector<RowZ> K(static_cast<std::size_t>(n), RowZ::Zero(nz));
  VectorZ next(nz), Vz(nz), Qz(nz), Quz(nz), VB(nz), e(nz);
  MatrixZ Vzz(nz, nz), Qzz(nz, nz), VA(nz, nz);

  TrajectoryResult res;
  // Rollout of the initial inputs.
  z.col(0) = p.z_initial;
  for (int k = 0; k < n; ++k) {
    step.step(z.col(k), u(k), next);
    if (!detail::all_finite(next))
      throw TrajectoryError("trajectory: the initial inputs make the motion diverge at t = " +
                            format_number((k + 1) * dt));
    z.col(k + 1) = next;
  }

  auto violations = [&](double& track, double& final_err) {
    track = 0.0;
    for (int k = 1; k <= n; ++k) track = std::max(track, std::abs(z(0, k)) - al.x_lim);
    final_err = wrapped_error_norm(z.col(n), p.z_target, links);
  };

  double rho = 0.0;
  double L = al.total(z, u, dt);
  bool derivatives_current = false;  // A, B at the current (z, u)
  for (int outer = 0; outer < o.max_outer_iterations && res.iterations < o.max_iterations &&
                     !(o.keep_going && !o.keep_going(res.iterations));
       ++outer) {
    res.outer_iterations = outer + 1;
    while (res.iterations < o.max_iterations) {
      if (o.keep_going && !o.keep_going(res.iterations)) break;
      ++res.iterations;
      if (!derivatives_current)
        for (int k = 0; k < n; ++k)
          step.step_derivatives(z.col(k), u(k), next, A[static_cast<std::size_t>(k)],
                                B[static_cast<std::size_t>(k)]);
      derivatives_current = true;
      // Backward pass.
      bool ok = true;
      double dV1 = 0.0, dV2 = 0.0;
      Vz = al.nu + al.mu * (z.col(n) - al.target);
      Vzz.setZero();
      Vzz.diagonal().setConstant(al.mu);
      al.add_track(z, n, Vz, Vzz);
      for (int k = n - 1; k >= 0; --k) {
        const MatrixZ& Ak = A[static_cast<std::size_t>(k)];
        const VectorZ& Bk = B[static_cast<std::size_t>(k)];
        RowZ& Kk = K[static_cast<std::size_t>(k)];
        if (al.reference)
          e = z.col(k) - al.reference->col(k);
        else
          e = z.col(k) - al.target;
        Qz = dt * al.Q.cwiseProduct(e);
        Qzz.setZero();
        Qzz.diagonal() = dt * al.Q;
        if (k >= 1) al.add_track(z, k, Qz, Qzz);
        const double Qu = dt * al.r * (u(k) - p.u_target) + Bk.dot(Vz);
        VA.noalias() = Vzz * Ak;
        VB.noalias() = Vzz * Bk;
        Qz.noalias() += Ak.transpose() * Vz;
        Qzz.noalias() += Ak.transpose() * VA;
        Quz.noalias() = Ak.transpose() * VB;
        const double Quu = dt * al.r + Bk.dot(VB);
        const double Quu_reg = Quu + rho * Bk.squaredNorm();
        if (!(Quu_reg > 0) || !std::isfinite(Quu_reg)) {
          ok = false;
          break;
        }
        double kk = -Qu / Quu_reg;
        const double unew = u(k) + kk;
        if (unew > u_lim || unew < -u_lim) {
          kk = std::clamp(unew, -u_lim, u_lim) - u(k);
          Kk.setZero();
        } else {
          Kk.noalias() = (-1.0 / Quu_reg) * Quz.transpose();
          if (rho > 0) Kk.noalias() -= (rho / Quu_reg) * (Ak.transpose() * Bk).transpose();
        }
        kff(k) = kk;
        dV1 += kk * Qu;
        dV2 += 0.5 * kk * kk * Quu;
        // V_z = Q_z + Kᵀ (Q_uu k + Q_u) + Q_uz k; V_zz = Q_zz + Kᵀ Q_uu K + Kᵀ Q_uzᵀ + Q_uz K.
        Vz = Qz;
        Vz.noalias() += (Quu * kk + Qu) * Kk.transpose();
        Vz.noalias() += kk * Quz;
        Vzz = Qzz;
        for (int j = 0; j < nz; ++j)
          for (int i = 0; i < nz; ++i)
            Vzz(i, j) += Quu * Kk(i) * Kk(j) + Kk(i) * Quz(j) + Quz(i) * Kk(j);
      }
      if (!ok) {
        rho = std::max(rho * 10, 1e-6);
        if (rho > 1e10) break;
        continue;
      }
      // Forward pass with a backtracking line search.
      bool accepted = false;
      double L_new = L;
      for (double alpha = 1.0; alpha >= 1.0 / 1024 && !accepted; alpha *= 0.5) {
        z_new.col(0) = p.z_initial;
        bool finite = true;
        for (int k = 0; k < n && finite; ++k) {
          double du = alpha * kff(k);
          const RowZ& Kk = K[static_cast<std::size_t>(k)];
          for (int i = 0; i < nz; ++i) du += Kk(i) * (z_new(i, k) - z(i, k));
          u_new(k) = std::clamp(u(k) + du, -u_lim, u_lim);
          step.step(z_new.col(k), u_new(k), next);
          finite = detail::all_finite(next);
          z_new.col(k + 1) = next;
        }
        if (!finite) continue;
        L_new = al.total(z_new, u_new, dt);
        const double expected = -(alpha * dV1 + alpha * alpha * dV2);
        if (L_new < L && (expected <= 0 || (L - L_new) >= 1e-4 * expected)) accepted = true;
      }
      if (!accepted) {
        rho = std::max(rho * 10, 1e-6);
        if (rho > 1e10) break;
        continue;
      }
      derivatives_current = false;
      const double decrease = L - L_new;
      z.swap(z_new);
      u.swap(u_new);
      L = L_new;
      rho = rho > 1e-6 ? rho / 10 : 0.0;
      if (decrease < 1e-5 * std::max(1.0, std::abs(L))) break;
    }
    double track = 0, final_err = 0;
    violations(track, final_err);
    if (track <= o.tolerance && final_err <= o.tolerance) {
      res.converged = true;
      break;
    }
    // Multiplier and penalty updates.
    for (int k = 1; k <= n; ++k) {
      al.lambda_upper(k) = std::max(0.0, al.lambda_upper(k) + al.mu * (z(0, k) - al.x_lim));
      al.lambda_lower(k) = std::max(0.0, al.lambda_lower(k) + al.mu * (-z(0, k) - al.x_lim));
    }
    al.nu += al.mu * (z.col(n) - al.target);
    al.mu = std::min(al.mu * o.penalty_factor, o.penalty_max);
    rho = 0.0;
    L = al.total(z, u, dt);
  }
  res.z = z;
  res.u = u;
  res.cost = al.objective(z, u, dt);
  violations(res.constraint_violation, res.final_state_error);
  res.constraint_violation = std::max(0.0, res.constraint_violation);
  return res;
}

namespace detail {
inline Eigen::VectorXd feedback_weights(const TrajectoryOptions& o, int links) {
  const int nz = 2 * (links + 1);
  if (o.feedback_state_weights.size()) {
    require_vector("feedback_state_weights", o.feedback_state_weights, nz);
    for (int i = 0; i < nz; ++i)
      if (o.feedback_state_weights(i) < 0)
        fail("feedback_state_weights[" + std::to_string(i) + "]",
             "must be >= 0, got " + format_number(o.feedback_state_weights(i)));
    return o.feedback_state_weights;
  }
  Eigen::VectorXd w = Eigen::VectorXd::Ones(nz);
  w(0) = 10;
  w.segment(1, links).setConstant(100);
  return w;
}
}  // namespace detail

/// The plan of a maneuver found by optimize_trajectory: TVLQR gains along it and `hold` seconds
/// of LQR at the target. With the per-sample weights Q_d = Q_fb dt, r_d = r_fb dt and the RK4
/// step's Jacobians (A_k, B_k) along the nominal, the hold gain K_∞ comes from the DARE at
/// (z_target, u_target) (dlqr) and the maneuver's from the Riccati recursion started at its
/// solution P_N = X_∞:
///   K_k = (r_d + B_kᵀ P_{k+1} B_k)⁻¹ B_kᵀ P_{k+1} A_k,
///   P_k = Q_d + A_kᵀ P_{k+1} (A_k − B_k K_k)   (symmetrized),
/// so the gains run smoothly into the hold's. Throws InvalidArgument for hold < 0 or a bad
/// weight, and when the hold's LQR does not exist.
template <typename Discretization>
Plan make_plan(Discretization& step, int links, const TrajectoryProblem& p,
               const TrajectoryResult& r, const TrajectoryOptions& o, double hold) {
  // At least one hold row: after the plan's end the controller is the LQR at the target.
  const long held = detail::hold_rows(hold, p.dt);
  const int nz = step.state_size(), n = static_cast<int>(r.u.size());
  const double dt = p.dt;
  const Eigen::VectorXd w = detail::feedback_weights(o, links);
  if (!(o.feedback_input_weight > 0) || !std::isfinite(o.feedback_input_weight))
    detail::fail("feedback_input_weight",
                 "must be > 0, got " + format_number(o.feedback_input_weight));
  const Eigen::MatrixXd Qd = (dt * w).asDiagonal();
  const double rd = dt * o.feedback_input_weight;
  typename Discretization::VectorZ next(nz), B(nz);
  typename Discretization::MatrixZ A(nz, nz);
  step.step_derivatives(p.z_target, p.u_target, next, A, B);
  const Lqr<double> hold_lqr =
      dlqr(MatrixX<double>(A), MatrixX<double>(B), Qd, MatrixX<double>::Constant(1, 1, rd));

  Plan plan;
  plan.dt = dt;
  plan.u_max = p.u_max;
  plan.links = links;
  plan.maneuver_rows = n;
  plan.optimization = r;
  const Eigen::Index rows = n + held;
  plan.z.resize(nz, rows);
  plan.u.resize(rows);
  plan.K.resize(rows, nz);
  Eigen::MatrixXd P = hold_lqr.X, Acl(nz, nz);
  for (int k = n - 1; k >= 0; --k) {
    step.step_derivatives(r.z.col(k), r.u(k), next, A, B);
    const Eigen::VectorXd PB = P * B;
    const double s = rd + B.dot(PB);
    plan.K.row(k) = (A.transpose() * PB).transpose() / s;
    Acl = A;
    Acl.noalias() -= B * plan.K.row(k);
    P = Qd + A.transpose() * P * Acl;
    P = 0.5 * (P + P.transpose()).eval();
    plan.z.col(k) = r.z.col(k);
    plan.u(k) = r.u(k);
  }
  for (Eigen::Index k = n; k < rows; ++k) {
    plan.z.col(k) = p.z_target;
    plan.u(k) = p.u_target;
    plan.K.row(k) = hold_lqr.K.row(0);
  }
  return plan;
}

namespace detail {

/// One guess of the multi-start.
struct StartSpec {
  enum Kind { given, path, pump, relaxed_track } kind = given;
  std::string name;
  double angle_weight = 0.0;  ///< path: the tracking stage's weight on the angles
  int tracking_iterations = 0;
  double sign = 0.0;  ///< pump: the first swing's direction
};

/// The smooth state path from z_initial to z_target: positions q_0 + s(τ)(q_T − q_0) with
/// s = 3τ² − 2τ³ (τ = t/T, at rest at both ends), rates its derivative (angles unwrapped).
inline Eigen::MatrixXd smooth_path(const TrajectoryProblem& p, int n) {
  const Eigen::Index nz = p.z_initial.size(), nv = nz / 2;
  Eigen::MatrixXd ref(nz, n + 1);
  for (int k = 0; k <= n; ++k) {
    const double tau = static_cast<double>(k) / n;
    const double s = tau * tau * (3.0 - 2.0 * tau), ds = 6.0 * tau * (1.0 - tau) / p.t_final;
    ref.col(k).head(nv) = p.z_initial.head(nv) + s * (p.z_target.head(nv) - p.z_initial.head(nv));
    ref.col(k).tail(nv) = ds * (p.z_target.head(nv) - p.z_initial.head(nv));
  }
  return ref;
}

/// The slowest oscillation frequency ω [rad/s] of the RK4 step linearized at (z_initial,
/// u_target): arg μ / dt of its eigenvalues μ; 0 when no mode oscillates (e.g. from upright).
template <int N>
double slowest_oscillation(Rk4Discretization<N>& step, const TrajectoryProblem& p) {
  typename Rk4Discretization<N>::VectorZ next(p.z_initial.size()), B(p.z_initial.size());
  typename Rk4Discretization<N>::MatrixZ A(p.z_initial.size(), p.z_initial.size());
  step.step_derivatives(p.z_initial, p.u_target, next, A, B);
  const Eigen::EigenSolver<Eigen::MatrixXd> es(Eigen::MatrixXd(A), false);
  double omega = 0.0;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const double w = std::abs(std::arg(es.eigenvalues()(i))) / p.dt;
    if (std::abs(es.eigenvalues()(i).imag()) > 1e-9 && (omega == 0.0 || w < omega)) omega = w;
  }
  return omega;
}

/// One start: its guess, then optimize_trajectory with the problem's options (and `keep_going`,
/// counted from the start's first iteration). A guess whose rollout diverges is an unconverged
/// start with an infinite final-state error.
template <int N>
TrajectoryResult run_start(Rk4Discretization<N>& step, int links, const TrajectoryProblem& p,
                           const TrajectoryOptions& o, const StartSpec& s, double omega,
                           const std::function<bool(int)>& keep_going) {
  const int n = sample_count(p.t_final, p.dt), nz = static_cast<int>(p.z_initial.size());
  const double u_lim = (1 - o.margin) * p.u_max;
  TrajectoryOptions run = o;
  run.keep_going = keep_going;
  int before = 0;
  TrajectoryProblem q = p;
  if (s.kind == StartSpec::path || s.kind == StartSpec::relaxed_track) {
    // Stage 1: track the smooth path (weights x 1, angles w, rates 0.1), the final condition a
    // weak penalty, a few iterations: inputs that follow it roughly.
    if (s.kind == StartSpec::relaxed_track) q.x_max = p.x_max * 4.0 / 3.0;
    TrajectoryOptions track = o;
    track.state_reference = smooth_path(p, n);
    track.state_weights = Eigen::VectorXd::Constant(nz, 0.1);
    track.state_weights(0) = 1.0;
    track.state_weights.segment(1, links).setConstant(s.angle_weight);
    track.max_outer_iterations = 1;
    track.max_iterations = s.tracking_iterations;
    track.penalty = 1e-3;
    track.penalty_max = std::max(track.penalty_max, track.penalty);
    track.initial_inputs.resize(0);
    track.keep_going = nullptr;
    const TrajectoryResult r1 = optimize_trajectory(step, links, q, track);
    before = r1.iterations;
    run.initial_inputs = r1.u;
  } else if (s.kind == StartSpec::pump) {
    // One period of u_target ± 0.3 u_lim sin(ω t), then u_target.
    run.initial_inputs = Eigen::VectorXd::Constant(n, p.u_target);
    const double amplitude = 0.3 * (std::isfinite(u_lim) ? u_lim : 1.0);
    for (int k = 0; k < n; ++k) {
      const double t = k * p.dt;
      if (omega * t < 2.0 * EIGEN_PI)
        run.initial_inputs(k) = std::clamp(p.u_target + s.sign * amplitude * std::sin(omega * t), -u_lim, u_lim);
    }
  }
  if (keep_going) run.keep_going = [&keep_going, before](int it) { return keep_going(before + it); };
  if (s.kind == StartSpec::given) return optimize_trajectory(step, links, p, run);
  TrajectoryResult r;
  try {
    if (s.kind == StartSpec::relaxed_track) {
      r = optimize_trajectory(step, links, q, run);  // the roomier track, then the true one
      before += r.iterations;
      run.initial_inputs = r.u;
    }
    r = optimize_trajectory(step, links, p, run);
  } catch (const TrajectoryError&) {
    r = TrajectoryResult{};
    r.final_state_error = std::numeric_limits<double>::infinity();
  }
  r.iterations += before;
  return r;
}

}  // namespace detail

/// The swing-up (or any rest-to-rest move) of a model: optimize_trajectory with the analytic RK4
/// step, then make_plan. A one-link model with a run-time link count is solved as
/// Model<double, 1> (fixed-size steps: a third faster).
///
/// With o.multi_start (the default) iLQR runs from several guesses, each a local search, on
/// o.threads threads, and the least-effort converged motion wins (ties: the earlier start):
///   1. the given guess (initial_inputs, else u_target: "zero input");
///   2. a first stage of 60 iterations that tracks the smooth state path from z_initial to
///      z_target (smooth_path; weights 1 on x, 1 on the angles, 0.1 on the rates), whose
///      inputs start iLQR;
///   3.–4. one period of energy pumping, u_target ± 0.3 u_lim sin(ω t) at the slowest
///      oscillation of the linearized step at z_initial (both first-swing directions; none
///      when nothing oscillates there);
///   5. only when none of these converged and the track is finite: a path start (angle weight
///      10, 20 iterations) solved on a track 4/3 as long, then warm-started on the true one
///      (continuation in x_max).
/// Starts 2–4 get a budget of max(300, 3·(start 1's iterations)) iterations when start 1
/// converged, else max_iterations; a start that has not converged within it counts as
/// unconverged, whenever it ran, so the result depends on the problem alone, not on the threads.
/// plan.starts reports every start. Throws TrajectoryError when no start converged (what() gives
/// the best final-state error and the track violation reached), InvalidArgument on bad input.
template <int N>
Plan plan_trajectory(const Model<double, N>& model, const TrajectoryProblem& p,
                     const TrajectoryOptions& o = {}, double hold = 5.0) {
  detail::hold_rows(hold, p.dt);  // before the optimization: a bad hold fails at once
  if constexpr (N == Eigen::Dynamic) {
    if (model.links() == 1)
      return plan_trajectory(Model<double, 1>(model.description()), p, o, hold);
  }
  detail::sample_count(p.t_final, p.dt);
  if (o.threads < 0) detail::fail("threads", "must be >= 0 (0: every hardware thread), got " + std::to_string(o.threads));
  Rk4Discretization<N> step(model, p.dt);
  detail::check_problem(p, step.state_size(), o);
  using Spec = detail::StartSpec;
  std::vector<Spec> specs{{Spec::given, o.initial_inputs.size() ? "given inputs" : "zero input"}};
  double omega = 0.0;
  if (o.multi_start) {
    specs.push_back({Spec::path, "smooth path", 1.0, 60});
    omega = detail::slowest_oscillation(step, p);
    if (omega > 0) {
      specs.push_back({Spec::pump, "pump +", 0, 0, 1.0});
      specs.push_back({Spec::pump, "pump -", 0, 0, -1.0});
    }
  }
  std::vector<TrajectoryResult> results(specs.size());
  std::vector<std::exception_ptr> errors(specs.size());
  std::atomic<int> budget{o.max_iterations};
  const auto run_specs = [&](std::size_t first, std::size_t last) {
    std::atomic<std::size_t> next{first};
    const auto worker = [&] {
      Rk4Discretization<N> own(model, p.dt);
      for (std::size_t i = next++; i < last; i = next++) {
        // The caller's keep_going holds for every start; starts 2.. also stop at the budget.
        const std::function<bool(int)> keep =
            i == 0 ? o.keep_going : [&budget, &o](int it) {
              return it < budget.load() && (!o.keep_going || o.keep_going(it));
            };
        try {
          results[i] = detail::run_start(own, model.links(), p, o, specs[i], omega, keep);
        } catch (...) {
          errors[i] = std::current_exception();
          if (i == 0) budget = 0;  // the others stop: the given start's error is the result
        }
        if (i == 0 && results[0].converged)
          budget = std::min(o.max_iterations, std::max(300, 3 * results[0].iterations));
      }
    };
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    const std::size_t threads =
        std::min<std::size_t>(last - first, o.threads > 0 ? static_cast<std::size_t>(o.threads) : hw);
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
  };
  run_specs(0, specs.size());
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  const auto accepted = [&](std::size_t i) {
    return results[i].converged && (i == 0 || results[i].iterations <= budget.load());
  };
  bool any = false;
  for (std::size_t i = 0; i < specs.size(); ++i) any = any || accepted(i);
  if (o.multi_start && !any && std::isfinite(p.x_max)) {
    specs.push_back({Spec::relaxed_track, "path on a 4/3 track, then the track", 10.0, 20});
    results.emplace_back();
    errors.emplace_back();
    run_specs(specs.size() - 1, specs.size());
    if (errors.back()) std::rethrow_exception(errors.back());
  }
  Plan best;
  std::size_t winner = specs.size();
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (accepted(i) && (winner == specs.size() || results[i].cost < results[winner].cost)) winner = i;
  std::vector<StartReport> reports;
  std::size_t closest = 0;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    StartReport r;
    r.name = specs[i].name;
    r.converged = accepted(i);
    r.over_budget = i > 0 && results[i].iterations >= budget.load() && !accepted(i);
    r.iterations = r.over_budget ? budget.load() : results[i].iterations;
    r.cost = results[i].cost;
    r.final_state_error = results[i].final_state_error;
    r.constraint_violation = results[i].constraint_violation;
    reports.push_back(r);
    if (results[i].final_state_error < results[closest].final_state_error) closest = i;
  }
  if (winner == specs.size()) {
    const TrajectoryResult& r = results[closest];
    int iterations = 0;
    for (const StartReport& s : reports) iterations += s.iterations;
    throw TrajectoryError("no trajectory found in " + std::to_string(iterations) +
                          " iterations" + (specs.size() > 1 ? " over " + std::to_string(specs.size()) + " starts" : std::string()) +
                          ": best final-state "
                          "error " +
                          format_number(r.final_state_error) + " (tolerance " +
                          format_number(o.tolerance) + "), track violation " +
                          format_number(r.constraint_violation) +
                          " m; try a longer t_final, a larger u_max or x_max");
  }
  best = make_plan(step, model.links(), p, results[winner], o, hold);
  if (o.multi_start) {
    best.starts = reports;
    best.winning_start = static_cast<int>(winner);
  }
  return best;
}

/// The double instantiations ipend's own programs share (src/trajectory_instances.cpp, declared
/// extern where IPEND_EXTERN_CONTROL is defined, as lqr.hpp's): the optimizer on the RK4 step,
/// the plan and the multi-start, for run-time link counts and the one-link twin.
#define IPEND_TRAJECTORY_INSTANCES(PREFIX)                                                        \
  PREFIX TrajectoryResult optimize_trajectory<Rk4Discretization<Eigen::Dynamic>>(                 \
      Rk4Discretization<Eigen::Dynamic>&, int, const TrajectoryProblem&,                          \
      const TrajectoryOptions&);                                                                  \
  PREFIX TrajectoryResult optimize_trajectory<Rk4Discretization<1>>(                              \
      Rk4Discretization<1>&, int, const TrajectoryProblem&, const TrajectoryOptions&);            \
  PREFIX Plan plan_trajectory<Eigen::Dynamic>(const Model<double, Eigen::Dynamic>&,               \
                                              const TrajectoryProblem&, const TrajectoryOptions&, \
                                              double);                                            \
  PREFIX Plan plan_trajectory<1>(const Model<double, 1>&, const TrajectoryProblem&,               \
                                 const TrajectoryOptions&, double);
#ifdef IPEND_EXTERN_CONTROL
IPEND_TRAJECTORY_INSTANCES(extern template)
#endif

}  // namespace ipend
