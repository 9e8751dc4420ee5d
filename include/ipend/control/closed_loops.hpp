// SPDX-License-Identifier: MIT
#pragma once

/// Many sampled closed loops at once, each from its own initial state, and what each did: the
/// kernel of the sweeps (regions of attraction, Monte Carlo robustness; docs/SWEEPS.md). The
/// controller is a Plan (an LQR is a one-row plan, open loop a plan with u = 0): at
/// t_k = grid_time(t0, k, dt) it reads z(t_k) and holds u_k = clamp(u*_k − K_k (z − z*_k), ±u_max)
/// over [t_k, t_k+1) (the last interval ends at t_end); each interval is cut into equal RK4 steps
/// of at most `step` (the rules of simulate_sampled with the rk4 stepper and dt = the period).
/// The rows are stepped together by step_rows (SIMD lanes for n ≤ 2), and every row gets the
/// same bits whatever the rows around it, so a sweep's result does not depend on how its points
/// are cut into tasks.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ipend/control/plan.hpp"
#include "ipend/core/check.hpp"
#include "ipend/integration/batch.hpp"
#include "ipend/integration/time_grid.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// What one closed-loop run did.
struct LoopOutcome {
  /// The run stayed finite and within the rail, and |z(t_end) − z*|_∞ ≤ tol (angles wrapped).
  bool success = false;
  double peak_u = 0.0;  ///< max |u_k| applied [N, or m/s² for acceleration input]
  double peak_x = 0.0;  ///< max |x| over the initial state and every RK4 step end [m]
  /// |z − z*|_∞ (angle entries wrapped into (−π, π]) where the run ended: at t_end, or at the
  /// step end that left the rail; +inf when the state or the input stopped being finite.
  double final_error = std::numeric_limits<double>::infinity();
};

/// When a closed-loop run counts as a success, and how it is integrated.
struct LoopCriteria {
  double t_end = 10.0;  ///< end of every run [s] (runs start at the plan's t0)
  double step = 1e-3;   ///< largest RK4 step [s]
  double tol = 0.01;    ///< success: |z(t_end) − z*|_∞ ≤ tol
  /// A run ends (and fails) at the first step end with |x| > rail [m]; +inf: no rail.
  double rail = std::numeric_limits<double>::infinity();
  Eigen::VectorXd target;  ///< z* (2n + 2 entries)
};

/// Throws InvalidArgument naming the first bad part of a plan for a model with `links` links:
/// dt > 0 and t0 finite, u_max > 0 (+inf: none), as many states, inputs and gain rows as
/// rows() ≥ 1, 2n + 2 state entries and gains per row, all finite.
inline void check_plan(const Plan& plan, int links) {
  const Eigen::Index nz = 2 * (links + 1), rows = plan.rows();
  detail::require_finite("plan.t0", plan.t0);
  if (!(std::isfinite(plan.dt) && plan.dt > 0))
    throw InvalidArgument("plan.dt: must be > 0 and finite, got " + format_number(plan.dt));
  if (!(plan.u_max > 0))
    throw InvalidArgument("plan.u_max: must be > 0 (inf: no bound), got " + format_number(plan.u_max));
  if (plan.links != links)
    throw InvalidArgument("plan.links: the plan is for " + std::to_string(plan.links) +
                          " links, the model has " + std::to_string(links));
  if (rows < 1) throw InvalidArgument("plan.u: needs at least one row, got 0");
  if (plan.z.rows() != nz || plan.z.cols() != rows)
    throw InvalidArgument("plan.z: expected " + std::to_string(nz) + " x " + std::to_string(rows) +
                          " (states by rows), got " + std::to_string(plan.z.rows()) + " x " +
                          std::to_string(plan.z.cols()));
  if (plan.K.rows() != rows || plan.K.cols() != nz)
    throw InvalidArgument("plan.K: expected " + std::to_string(rows) + " x " + std::to_string(nz) +
                          " (rows by states), got " + std::to_string(plan.K.rows()) + " x " +
                          std::to_string(plan.K.cols()));
  if (!plan.z.allFinite()) throw InvalidArgument("plan.z: every entry must be finite");
  if (!plan.u.allFinite()) throw InvalidArgument("plan.u: every entry must be finite");
  if (!plan.K.allFinite()) throw InvalidArgument("plan.K: every entry must be finite");
}

/// Throws InvalidArgument naming the first bad field of c for runs from t0 with states of nz
/// entries: t_end finite and > t0, step > 0 with at most 1e9 steps per run, tol ≥ 0 finite,
/// rail > 0 (+inf: none), a finite target of nz entries.
inline void check_loop_criteria(const LoopCriteria& c, double t0, Eigen::Index nz) {
  detail::require_finite("t_end", c.t_end);
  if (!(c.t_end > t0))
    throw InvalidArgument("t_end: must be > the start time " + format_number(t0) + ", got " +
                          format_number(c.t_end));
  if (!(std::isfinite(c.step) && c.step > 0))
    throw InvalidArgument("step: must be > 0 and finite, got " + format_number(c.step));
  if (!((c.t_end - t0) / c.step <= 1e9))
    throw InvalidArgument("step: gives more than 1e9 steps per run, got " + format_number(c.step));
  if (!(std::isfinite(c.tol) && c.tol >= 0))
    throw InvalidArgument("tol: must be >= 0 and finite, got " + format_number(c.tol));
  if (!(c.rail > 0)) throw InvalidArgument("rail: must be > 0 (inf: none), got " + format_number(c.rail));
  if (c.target.size() != nz)
    throw InvalidArgument("target: expected " + std::to_string(nz) + " entries, got " +
                          std::to_string(c.target.size()));
  if (!c.target.allFinite()) throw InvalidArgument("target: every entry must be finite");
}

/// The workspace of closed-loop runs of one model, for up to max_rows rows at a time: run()
/// allocates nothing.
template <int N = Eigen::Dynamic>
class ClosedLoops {
 public:
  ClosedLoops(const Model<double, N>& model, Eigen::Index max_rows)
      : model_(model), sd_(model), nz_(2 * model.nv()), max_rows_(max_rows),
        z_(static_cast<std::size_t>(max_rows * nz_)), u_(static_cast<std::size_t>(max_rows)),
        row_(static_cast<std::size_t>(max_rows)) {}

  /// Runs rows r = 0 … rows−1 of z0 (row-major, 2n + 2 values per row: q then v) under the
  /// plan from plan.t0 to c.t_end and writes out[r]. Throws InvalidArgument for a bad plan or
  /// criteria (check_plan, check_loop_criteria), rows ∉ [0, max_rows] or a non-finite z0 row.
  void run(const Plan& plan, const LoopCriteria& c, const double* z0, Eigen::Index rows,
           LoopOutcome* out) {
    check_plan(plan, model_.links());
    check_loop_criteria(c, plan.t0, nz_);
    if (rows < 0 || rows > max_rows_)
      throw InvalidArgument("rows: must be in [0, " + std::to_string(max_rows_) + "], got " +
                            std::to_string(rows));
    for (Eigen::Index r = 0; r < rows; ++r)
      if (!Eigen::Map<const Eigen::VectorXd>(z0 + r * nz_, nz_).allFinite())
        throw InvalidArgument("z0: row " + std::to_string(r) + " must be finite");
    for (Eigen::Index r = 0; r < rows; ++r) {
      for (Eigen::Index j = 0; j < nz_; ++j) z_[index(r, j)] = z0[r * nz_ + j];
      row_[static_cast<std::size_t>(r)] = r;
      out[r] = LoopOutcome{};
      out[r].peak_x = std::abs(z0[r * nz_]);
    }
    active_ = rows;
    const long intervals = grid_pieces(c.t_end - plan.t0, plan.dt);
    for (long k = 0; k < intervals && active_ > 0; ++k) {
      const double a = grid_time(plan.t0, static_cast<std::size_t>(k), plan.dt);
      const double b =
          k + 1 == intervals ? c.t_end : grid_time(plan.t0, static_cast<std::size_t>(k + 1), plan.dt);
      const Eigen::Index plan_row = std::min<Eigen::Index>(k, plan.rows() - 1);
      for (Eigen::Index i = active_ - 1; i >= 0; --i) {
        const double u = plan.control_row(plan_row, state(i));
        LoopOutcome& o = out[row_[static_cast<std::size_t>(i)]];
        if (!std::isfinite(u)) {
          end_row(i);  // diverged: final_error stays +inf
          continue;
        }
        u_[static_cast<std::size_t>(i)] = u;
        o.peak_u = std::max(o.peak_u, std::abs(u));
      }
      const long steps = grid_pieces(b - a, c.step);
      const double h = (b - a) / static_cast<double>(steps);
      for (long s = 0; s < steps && active_ > 0; ++s) {
        step_rows(model_, sd_, z_.data(), u_.data(), 0, active_, h, 1, StepMethod::rk4);
        for (Eigen::Index i = active_ - 1; i >= 0; --i) {
          LoopOutcome& o = out[row_[static_cast<std::size_t>(i)]];
          if (!state(i).allFinite()) {
            end_row(i);
            continue;
          }
          const double x = std::abs(z_[index(i, 0)]);
          o.peak_x = std::max(o.peak_x, x);
          if (x > c.rail) {
            o.final_error = wrapped_error_norm(state(i), c.target, model_.links());
            end_row(i);
          }
        }
      }
    }
    for (Eigen::Index i = 0; i < active_; ++i) {
      LoopOutcome& o = out[row_[static_cast<std::size_t>(i)]];
      o.final_error = wrapped_error_norm(state(i), c.target, model_.links());
      o.success = o.final_error <= c.tol;
    }
  }

 private:
  std::size_t index(Eigen::Index i, Eigen::Index j) const { return static_cast<std::size_t>(i * nz_ + j); }
  Eigen::Map<const Eigen::VectorXd> state(Eigen::Index i) const {
    return Eigen::Map<const Eigen::VectorXd>(z_.data() + i * nz_, nz_);
  }
  /// Active row i ends: the last active row takes its place (rows are independent, so where a
  /// row sits changes none of its bits).
  void end_row(Eigen::Index i) {
    const Eigen::Index last = --active_;
    if (i == last) return;
    for (Eigen::Index j = 0; j < nz_; ++j) z_[index(i, j)] = z_[index(last, j)];
    u_[static_cast<std::size_t>(i)] = u_[static_cast<std::size_t>(last)];
    row_[static_cast<std::size_t>(i)] = row_[static_cast<std::size_t>(last)];
  }

  const Model<double, N>& model_;
  StepData<double, N> sd_;
  Eigen::Index nz_, max_rows_, active_ = 0;
  std::vector<double> z_, u_;
  std::vector<Eigen::Index> row_;
};

}  // namespace ipend
