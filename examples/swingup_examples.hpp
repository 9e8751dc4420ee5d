// SPDX-License-Identifier: MIT
#pragma once

/// The three swing-up examples of docs/SWINGUP.md, shared by examples/swingup.cpp, the tests and
/// the benchmark: model file, horizon, sample time and limits.

#include <ipend/control/equilibria.hpp>
#include <ipend/control/trajectory_optimization.hpp>
#include <string>
#include <vector>

namespace ipend::examples {

struct SwingupExample {
  const char* name;    ///< "single", "double", "triple"
  const char* model;   ///< file in examples/models/
  double t_final;      ///< maneuver time T [s]
  double dt;           ///< sample time [s]
  double u_max;        ///< input bound: N (force input) or m/s² (acceleration input)
  double x_max;        ///< track half-length [m]
  const char* source;  ///< where the model and the limits come from
};

/// Single: Quanser IP02 + long pendulum with the cart weight; 8.6 N is the force of Quanser's
/// swing-up lab cap of 5 V (η_m η_g K_g K_t · 5 V / (R_m r_mp), config_ip02.m, d_swing_up.m),
/// 0.35 m half the usable 0.814 m stroke less 5 cm. Double: Bogdanov's (2004) frictionless double
/// pendulum, limits stated here (60 N, ±1 m). Triple: the TU Ilmenau triple pendulum (Jahn,
/// Watermann & Reger, Automatica 2020: links, CoGs, inertias, joint damping) driven by the cart
/// acceleration, limits stated here (40 m/s², ±0.8 m).
inline const std::vector<SwingupExample>& swingup_examples() {
  static const std::vector<SwingupExample> all{
      {"single", "quanser_ip02.json", 3.0, 0.02, 8.6, 0.35, "Quanser IP02 (config_ip02.m)"},
      {"double", "bogdanov.json", 3.0, 0.02, 60.0, 1.0, "Bogdanov 2004"},
      {"triple", "triple_ilmenau.json", 3.0, 0.01, 40.0, 0.8, "Jahn, Watermann & Reger 2020"},
  };
  return all;
}

/// The example's swing-up: hanging at rest → upright at rest within its horizon and limits.
template <int N>
TrajectoryProblem swingup_problem(const Model<double, N>& model, const SwingupExample& ex) {
  const int n = model.links(), nz = 2 * model.nv();
  TrajectoryProblem p;
  p.z_initial = p.z_target = Eigen::VectorXd::Zero(nz);
  p.z_initial.head(n + 1) = equilibrium_state(model, std::vector<bool>(n, false));
  p.z_target.head(n + 1) = equilibrium_state(model, std::vector<bool>(n, true));
  p.t_final = ex.t_final;
  p.dt = ex.dt;
  p.u_max = ex.u_max;
  p.x_max = ex.x_max;
  return p;
}

}  // namespace ipend::examples
