// SPDX-License-Identifier: MIT
#pragma once

/// The plan of a maneuver: the controller a swing-up executes (nominal states, inputs and gains,
/// then the hold at the target), and how the optimizer found it. The type only: the optimizer
/// that makes plans is trajectory_optimization.hpp, the file format io/plan_csv.hpp.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ipend/model/coordinates.hpp"

namespace ipend {

/// What the optimizer found: N inputs, N + 1 states (columns), and how it got there.
struct TrajectoryResult {
  Eigen::MatrixXd z;  ///< 2n+2 × N+1, z_0 = z_initial
  Eigen::VectorXd u;  ///< N inputs
  bool converged = false;
  int iterations = 0;                 ///< iLQR iterations
  int outer_iterations = 0;           ///< augmented-Lagrangian updates
  double cost = 0.0;                  ///< J (without the constraint terms)
  double final_state_error = 0.0;     ///< |z_N − z_target|_∞ (angles wrapped)
  double constraint_violation = 0.0;  ///< max(0, max_k |x_k| − (1 − margin) x_max)
};

/// One start of the swing-up's multi-start (plan_trajectory) and what it gave.
struct StartReport {
  std::string name;               ///< e.g. "zero input", "path, angle weight 10", "pump +"
  bool converged = false;         ///< met the conditions within the iteration budget
  bool over_budget = false;       ///< stopped (or converged too late) past the budget
  int iterations = 0;             ///< iLQR iterations, its tracking stage included
  double cost = 0.0;              ///< J of its last iterate
  double final_state_error = 0.0;
  double constraint_violation = 0.0;
};

/// A plan: the controller u(t, z) = clamp(u*_k − K_k (z − z*_k), ±u_max) for t in
/// [t_k, t_k + dt) (zero-order hold; angle errors wrapped into (−π, π]), rows k = 0 … N−1 the
/// maneuver (TVLQR gains along the optimized trajectory) and then the hold rows at the target
/// (its LQR gain). After the last row the last one applies.
struct Plan {
  double dt = 0.0;
  double t0 = 0.0;
  double u_max = std::numeric_limits<double>::infinity();
  int links = 0;
  int maneuver_rows = 0;          ///< rows of the maneuver; the rest hold the target
  Eigen::MatrixXd z;              ///< 2n+2 × rows: z*_k
  Eigen::VectorXd u;              ///< u*_k
  Eigen::MatrixXd K;              ///< rows × 2n+2
  TrajectoryResult optimization;  ///< how the maneuver was found (empty for a read plan)
  std::vector<StartReport> starts;  ///< every start of the multi-start, in order (empty: one start)
  int winning_start = -1;           ///< the index in `starts` of the start the plan is from

  Eigen::Index rows() const { return u.size(); }
  double time(Eigen::Index k) const { return t0 + static_cast<double>(k) * dt; }
  /// The row that applies at t: floor((t − t0)/dt) (to rounding), clamped to [0, rows − 1].
  Eigen::Index row_at(double t) const {
    const double s = std::floor((t - t0) / dt + 1e-9);
    if (!(s > 0)) return 0;
    return s >= static_cast<double>(rows() - 1) ? rows() - 1 : static_cast<Eigen::Index>(s);
  }
  /// u = clamp(u*_k − K_k (z − z*_k), ±u_max) with k = row_at(t).
  double control(double t, const Eigen::Ref<const Eigen::VectorXd>& z) const {
    return control_row(row_at(t), z);
  }
  /// u = clamp(u*_k − K_k (z − z*_k), ±u_max) for row k (0 ≤ k < rows()), angle errors wrapped.
  double control_row(Eigen::Index k, const Eigen::Ref<const Eigen::VectorXd>& z) const {
    double u_k = u(k);
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      double e = z(i) - this->z(i, k);
      if (i >= 1 && i <= links) e = wrap_angle(e);
      u_k -= K(k, i) * e;
    }
    return std::clamp(u_k, -u_max, u_max);
  }
};

}  // namespace ipend
