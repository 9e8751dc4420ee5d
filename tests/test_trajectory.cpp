// SPDX-License-Identifier: MIT
// Swing-up planning (control/trajectory_optimization.hpp, io/plan_csv.hpp) and sampled-data replay (simulate_sampled): the examples'
// plans replayed on the nonlinear model with dopri5 (not the RK4 step they were planned on), the
// first-order optimality conditions checked with finite-difference sensitivities, the hold's
// stability from a finite-difference Jacobian, the plan's control law and CSV by hand.
#include <doctest/doctest.h>

#include <cmath>
#include <ipend/io/json.hpp>
#include <ipend/integration/simulate.hpp>
#include <ipend/control/trajectory_optimization.hpp>
#include <ipend/io/plan_csv.hpp>
#include <sstream>
#include <string>

#include "../examples/swingup_examples.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

Description example_model(const examples::SwingupExample& ex) {
  return load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + ex.model);
}

using examples::swingup_problem;

/// Single IP02 hanging at rest at x = 0 → hanging at rest at x = 0.2 m in 1 s, no limits.
TrajectoryProblem sideways_move() {
  TrajectoryProblem p;
  p.z_initial = Eigen::VectorXd::Zero(4);
  p.z_initial(1) = EIGEN_PI;
  p.z_target = p.z_initial;
  p.z_target(0) = 0.2;
  p.t_final = 1.0;
  p.dt = 0.02;
  return p;
}

/// What a replay of a plan on the nonlinear model did.
struct Replay {
  double peak_u = 0, peak_x = 0;
  bool sampled_T = false;       ///< a sample fell on the end of the maneuver
  double angle_error_at_T = 0;  ///< max over links, wrapped, at the end of the maneuver
  Eigen::VectorXd z_final;
};

Replay replay(const Model<double>& model, const Plan& plan, const Eigen::VectorXd& z0, double t_end,
              double t_maneuver) {
  Replay r;
  SimulationOptions so;
  so.t_end = t_end;
  so.dt = plan.dt;
  so.rtol = 1e-9;
  so.atol = 1e-11;
  const int n = model.links();
  const SimulationResult res = simulate_sampled(
      model, z0,
      [&](double t, const StateRef& z) {
        const double u = plan.control(t, z);
        r.peak_u = std::max(r.peak_u, std::abs(u));
        return u;
      },
      plan.dt, so,
      [&](const Sample& s) {
        r.peak_x = std::max(r.peak_x, std::abs(s.z(0)));
        if (std::abs(s.t - t_maneuver) < 1e-9) r.sampled_T = true;
        if (std::abs(s.t - t_maneuver) < 1e-9)
          for (int i = 1; i <= n; ++i)
            r.angle_error_at_T =
                std::max(r.angle_error_at_T,
                         std::abs(wrap_angle(s.z(i) - plan.z(i, plan.rows() - 1))));
      });
  r.z_final = res.z_final;
  return r;
}

/// The example's swing-up: plan (the multi-start), its effort J at most `cost_bound`, then
/// replays from the exact and from perturbed initial states.
Plan check_swingup_example(const examples::SwingupExample& ex, double cost_bound) {
  const Model<double> model(example_model(ex));
  const int n = model.links();
  const TrajectoryProblem p = swingup_problem(model, ex);
  const TrajectoryOptions o;
  // A 3 s hold (the examples use 5 s) keeps the sanitizer build's replays short.
  const Plan plan = plan_trajectory(model, p, o, 3.0);
  INFO("example " << std::string(ex.name) << ": " << plan.optimization.iterations
                  << " iterations, final-state error " << plan.optimization.final_state_error
                  << ", J " << plan.optimization.cost);
  REQUIRE(plan.optimization.converged);
  CHECK(plan.optimization.cost <= cost_bound);
  // The plan is the least-effort converged start, and the report says so.
  REQUIRE(plan.starts.size() >= 4);
  int converged = 0;
  for (const StartReport& s : plan.starts) {
    INFO("start " << s.name << ": J " << s.cost << ", " << s.iterations << " iterations");
    if (s.converged) {
      ++converged;
      CHECK(s.cost >= plan.optimization.cost);
      CHECK(s.final_state_error <= o.tolerance);
    }
  }
  CHECK(converged >= 1);
  REQUIRE(plan.winning_start >= 0);
  CHECK(plan.starts[static_cast<std::size_t>(plan.winning_start)].cost == plan.optimization.cost);
  CHECK(plan.maneuver_rows == static_cast<int>(std::lround(ex.t_final / ex.dt)));
  CHECK(plan.rows() == plan.maneuver_rows + std::lround(3.0 / ex.dt));
  // The nominal keeps the planning limits (1 − margin of the true ones) exactly.
  const double u_lim = (1 - o.margin) * ex.u_max, x_lim = (1 - o.margin) * ex.x_max;
  CHECK(plan.optimization.u.cwiseAbs().maxCoeff() <= u_lim);
  CHECK(plan.optimization.z.row(0).cwiseAbs().maxCoeff() <= x_lim + o.tolerance);
  CHECK(plan.optimization.final_state_error <= o.tolerance);

  // The nominal obeys the true dynamics: its inputs, replayed open loop by dopri5, reproduce its
  // states over the first half second (before the instability amplifies the RK4 step's error).
  {
    std::vector<double> times, values;
    for (int k = 0; k < plan.maneuver_rows; ++k) {
      times.push_back(plan.time(k));
      values.push_back(plan.u(k));
    }
    SimulationOptions so;
    so.t_end = 0.5;
    so.dt = ex.dt;
    so.rtol = 1e-11;
    so.atol = 1e-12;
    double worst = 0;
    long k = 0;
    simulate(model, p.z_initial, InputSignal::held(times, values), so,
             [&](const Sample& s) { worst = std::max(worst, max_abs(s.z - plan.z.col(k++))); });
    // RK4's own error (dt = 0.02 s on the double: ~1e-4) sets the scale; planning on a model 1 %
    // off in one mass gives ~1e-2.
    INFO("open-loop replay of u*: max |z - z*| = " << worst);
    CHECK(worst < 1e-3);
  }

  const double t_end = plan.time(plan.rows() - 1) + plan.dt;
  for (double delta : {0.0, 0.02, -0.02}) {
    Eigen::VectorXd z0 = p.z_initial;
    z0.segment(1, n).array() += delta;
    const Replay r = replay(model, plan, z0, t_end, ex.t_final);
    INFO("initial angle error " << delta << ": final state " << r.z_final.transpose());
    CHECK(r.peak_u <= ex.u_max);
    CHECK(r.peak_x <= ex.x_max);
    REQUIRE(r.sampled_T);
    CHECK(r.angle_error_at_T < 0.05);  // the plan swung it up, the hold only keeps it
    for (int i = 1; i <= n; ++i)
      CHECK(std::abs(wrap_angle(r.z_final(i) - p.z_target(i))) < 0.01);
    CHECK(r.z_final.tail(n + 1).cwiseAbs().maxCoeff() < 0.05);
  }
  return plan;
}

}  // namespace

// The effort bounds: 1 % above the least J an independent direct collocation with Ipopt found
// for the same problems (the same RK4 discretization, cost, limits and margin; docs/SWINGUP.md,
// "Local optima"): single 0.51413, double 0.07667, triple 0.0679 to 0.0689 (the upper one).
TEST_CASE("swingup: the single pendulum example swings up and holds on the nonlinear model") {
  check_swingup_example(examples::swingup_examples()[0], 0.51413 * 1.01);
}

TEST_CASE("swingup: the double pendulum example swings up and holds on the nonlinear model") {
  check_swingup_example(examples::swingup_examples()[1], 0.07667 * 1.01);
}

TEST_CASE("swingup: the triple pendulum example swings up and holds on the nonlinear model") {
#if IPEND_UNDER_ASAN
  // The optimized build runs it. Instrumented it took 38 s of the sanitizer run's 158 s (the
  // longest case by 2.5x) repeating the double pendulum case's code (the optimizer, the RK4
  // step Jacobians, the TVLQR replay) at n = 3, whose forward dynamics and derivatives the
  // sanitizers see in test_aba.cpp and test_derivatives.cpp.
  skip_test("the sanitizers see this code in the double pendulum case; the optimized build runs it");
#else
  check_swingup_example(examples::swingup_examples()[2], 0.0689 * 1.01);
#endif
}

TEST_CASE("swingup: the triple pendulum on a 0.6 m track is solved by a start other than the zero input") {
#if IPEND_UNDER_ASAN
  skip_test("the sanitizers see this code in the double pendulum case; the optimized build runs it");
#else
  // From u = 0 iLQR does not converge in 2000 iterations here (the single-start release failed
  // with this problem); the collocation check found J = 0.478. Plan, bound, replay.
  examples::SwingupExample ex = examples::swingup_examples()[2];
  ex.x_max = 0.6;
  const Plan plan = check_swingup_example(ex, 0.478);
  CHECK(plan.starts[0].name == "zero input");
  CHECK_FALSE(plan.starts[0].converged);
  CHECK(plan.starts[0].iterations == TrajectoryOptions().max_iterations);
#endif
}

TEST_CASE("swingup: the multi-start gives the same plan and report on 1 and 4 threads") {
#if IPEND_UNDER_ASAN
  skip_test("two double-pendulum multi-starts: the optimized build runs it; the sanitizers see the threaded multi-start in the double pendulum case");
#else
  // The double: one of its starts runs out of its budget, which must not depend on timing.
  const examples::SwingupExample& ex = examples::swingup_examples()[1];
  const Model<double> model(example_model(ex));
  const TrajectoryProblem p = swingup_problem(model, ex);
  TrajectoryOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const Plan a = plan_trajectory(model, p, one, 0.0), b = plan_trajectory(model, p, four, 0.0);
  CHECK(a.u == b.u);
  CHECK(a.K == b.K);
  REQUIRE(a.starts.size() == b.starts.size());
  for (std::size_t i = 0; i < a.starts.size(); ++i) {
    INFO("start " << a.starts[i].name);
    CHECK(a.starts[i].converged == b.starts[i].converged);
    CHECK(a.starts[i].over_budget == b.starts[i].over_budget);
    CHECK(a.starts[i].iterations == b.starts[i].iterations);
  }
  // Without the multi-start the plan is the one run from u = 0 of optimize_trajectory.
  TrajectoryOptions single;
  single.multi_start = false;
  const Plan c = plan_trajectory(model, p, single, 0.0);
  Rk4Discretization<> step(model, p.dt);
  const TrajectoryResult r = optimize_trajectory(step, model.links(), p, single);
  CHECK(c.starts.empty());
  CHECK(c.optimization.u == r.u);
  CHECK(c.optimization.cost == r.cost);
#endif
}

TEST_CASE("swingup: a bad thread count is refused") {
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  TrajectoryOptions o;
  o.threads = -1;
  CHECK_THROWS_WITH_AS(plan_trajectory(model, swingup_problem(model, ex), o),
                       "threads: must be >= 0 (0: every hardware thread), got -1", InvalidArgument);
}

TEST_CASE("swingup: the same problem gives the same plan bit for bit") {
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  const TrajectoryProblem p = swingup_problem(model, ex);
  const Plan a = plan_trajectory(model, p), b = plan_trajectory(model, p);
  CHECK(a.z == b.z);
  CHECK(a.u == b.u);
  CHECK(a.K == b.K);
  std::ostringstream ta, tb;
  write_plan(ta, a);
  write_plan(tb, b);
  CHECK(ta.str() == tb.str());
}

TEST_CASE("swingup: a minimum-effort move meets the first-order optimality conditions") {
  // Single IP02, hanging at rest at x = 0 → hanging at rest at x = 0.2 m in 1 s, bounds far
  // away: minimize J = Σ dt ½ r (u_k / U)² subject to z_N(u) = z_target. At the optimum ∇J lies
  // in the row space of G = ∂z_N/∂u (∇J + Gᵀν = 0), G from central differences of rollouts.
  const Model<double> model(example_model(examples::swingup_examples()[0]));
  TrajectoryProblem p = sideways_move();
  p.u_max = 1000;
  p.x_max = 10;
  TrajectoryOptions o;
  o.tolerance = 1e-9;
  Rk4Discretization<> step(model, p.dt);
  const TrajectoryResult r = optimize_trajectory(step, 1, p, o);
  REQUIRE(r.converged);
  const int n = static_cast<int>(r.u.size());
  CHECK(r.u.cwiseAbs().maxCoeff() < 0.5 * (1 - o.margin) * p.u_max);  // bounds inactive
  auto rollout = [&](const Eigen::VectorXd& u) {
    StepData<double> sd(model);
    Eigen::VectorXd z = p.z_initial;
    for (int k = 0; k < n; ++k) z = rk4_step(model, sd, z, u(k), p.dt);
    return z;
  };
  CHECK(max_abs(rollout(r.u) - p.z_target) < 1e-8);
  Eigen::MatrixXd G(4, n);
  const double h = 1e-4;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd up = r.u, um = r.u;
    up(k) += h;
    um(k) -= h;
    G.col(k) = (rollout(up) - rollout(um)) / (2 * h);
  }
  const Eigen::VectorXd grad = p.dt / (p.u_max * p.u_max) * r.u;  // ∇J, input_weight 1
  const Eigen::VectorXd nu = (G * G.transpose()).ldlt().solve(-G * grad);
  const Eigen::VectorXd residual = grad + G.transpose() * nu;
  INFO("|grad J| = " << grad.norm() << ", |grad J + G' nu| = " << residual.norm());
  CHECK(residual.norm() < 1e-4 * grad.norm());
}

TEST_CASE("swingup: the hold gain stabilizes the RK4 step at the target") {
  // Spectral radius of A − B K at upright < 1, A and B by central differences of rk4_step.
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  const TrajectoryProblem p = swingup_problem(model, ex);
  const Plan plan = plan_trajectory(model, p, {}, 1.0);
  const Eigen::RowVectorXd K = plan.K.row(plan.rows() - 1);
  const int nz = 2 * model.nv();
  StepData<double> sd(model);
  Eigen::MatrixXd A(nz, nz);
  Eigen::VectorXd B(nz);
  const double h = 1e-6;
  for (int j = 0; j <= nz; ++j) {
    Eigen::VectorXd zp = p.z_target, zm = p.z_target;
    double up = 0, um = 0;
    if (j < nz) {
      zp(j) += h;
      zm(j) -= h;
    } else {
      up = h;
      um = -h;
    }
    const Eigen::VectorXd fp = rk4_step(model, sd, zp, up, p.dt);
    const Eigen::VectorXd fm = rk4_step(model, sd, zm, um, p.dt);
    if (j < nz)
      A.col(j) = (fp - fm) / (2 * h);
    else
      B = (fp - fm) / (2 * h);
  }
  const Eigen::VectorXcd open = Eigen::EigenSolver<Eigen::MatrixXd>(A).eigenvalues();
  const Eigen::VectorXcd closed =
      Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(A - B * K)).eigenvalues();
  CHECK(open.cwiseAbs().maxCoeff() > 1.05);  // upright is unstable without feedback
  CHECK(closed.cwiseAbs().maxCoeff() < 0.999);
  // The TVLQR gains end in the hold's: the last maneuver row is close to it.
  CHECK(max_abs(plan.K.row(plan.maneuver_rows - 1) - K) < 0.05 * max_abs(K));
}

TEST_CASE("swingup: bad problems are refused naming the field and the value") {
  const Model<double> model(example_model(examples::swingup_examples()[0]));
  const TrajectoryProblem good = swingup_problem(model, examples::swingup_examples()[0]);
  auto refused = [&](TrajectoryProblem p, const std::string& field, const std::string& value) {
    try {
      plan_trajectory(model, p);
      FAIL("no exception for " << field);
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      INFO(what);
      CHECK(what.rfind(field + ":", 0) == 0);
      CHECK(what.find(value) != std::string::npos);
    }
  };
  TrajectoryProblem p = good;
  p.t_final = 0;
  refused(p, "t_final", "got 0");
  p = good;
  p.t_final = 3.01;
  refused(p, "t_final", "whole number of samples");
  p = good;
  p.dt = -0.01;
  refused(p, "dt", "-0.01");
  p = good;
  p.u_max = 0;
  refused(p, "u_max", "got 0");
  p = good;
  p.x_max = std::nan("");
  refused(p, "x_max", "nan");
  p = good;
  p.z_initial(0) = 0.5;
  refused(p, "z_initial[0]", "0.5");
  p = good;
  p.z_target(0) = -0.4;
  refused(p, "z_target[0]", "-0.4");
  p = good;
  p.z_target(2) = std::nan("");
  refused(p, "z_target[2]", "nan");
  p = good;
  p.z_initial = Eigen::VectorXd::Zero(3);
  refused(p, "z_initial", "got 3");
  TrajectoryOptions o;
  o.margin = 1;
  try {
    plan_trajectory(model, good, o);
    FAIL("margin 1 accepted");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).rfind("margin:", 0) == 0);
  }
}

TEST_CASE("swingup: an unreachable target is an error with the best final-state error") {
  // 0.5 s and 8.6 N cannot lift the IP02's pendulum: the optimizer gives up and says so.
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  TrajectoryProblem p = swingup_problem(model, ex);
  p.t_final = 0.5;
  try {
    plan_trajectory(model, p);
    FAIL("an unreachable swing-up was reported as found");
  } catch (const TrajectoryError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("best final-state error") != std::string::npos);
  }
  Rk4Discretization<> step(model, p.dt);
  const TrajectoryResult r = optimize_trajectory(step, 1, p);
  CHECK_FALSE(r.converged);
  CHECK(r.final_state_error > 0.1);
}

TEST_CASE("plan: control is the clamped affine law of the row in force with wrapped angles") {
  Plan plan;
  plan.dt = 0.1;
  plan.t0 = 0;
  plan.u_max = 5;
  plan.links = 1;
  plan.maneuver_rows = 2;
  plan.z = Eigen::MatrixXd(4, 2);
  plan.z << 0.0, 0.1, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0;
  plan.u = Eigen::Vector2d(1.0, -1.0);
  plan.K = Eigen::MatrixXd(2, 4);
  plan.K << 1, 2, 3, 4, -1, 10, 0, 0;
  Eigen::Vector4d z(0.2, 0.6, 0.1, -0.1);
  // Row 0 on [0, 0.1): u = 1 − (1·0.2 + 2·0.1 + 3·0.1 + 4·(−0.1)) = 0.7.
  CHECK(plan.control(0.0, z) == doctest::Approx(0.7).epsilon(1e-15));
  CHECK(plan.control(0.0999, z) == doctest::Approx(0.7).epsilon(1e-15));
  // Row 1 from 0.1 on (and after the last row): u = −1 − (−1·0.1 + 10·0.6) = −6.9 → −5.
  CHECK(plan.control(0.1, z) == -5.0);
  CHECK(plan.control(100.0, z) == -5.0);
  // An angle one turn away is the same angle: θ = 0.6 + 2π gives the same u.
  Eigen::Vector4d turned = z;
  turned(1) += 2 * EIGEN_PI;
  CHECK(plan.control(0.05, turned) == doctest::Approx(0.7).epsilon(1e-12));
  z(1) = 0.0;  // row 1: −1 − (−0.1) = −0.9, inside the bound
  CHECK(plan.control(0.15, z) == doctest::Approx(-0.9).epsilon(1e-15));
}

TEST_CASE("plan: write_plan then read_plan gives the same numbers bit for bit") {
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  const Plan plan = plan_trajectory(model, swingup_problem(model, ex), {}, 1.0);
  std::stringstream text;
  write_plan(text, plan);
  const Plan back = read_plan(text, 1, ex.u_max, "plan.csv");
  CHECK(back.rows() == plan.rows());
  CHECK(back.z == plan.z);
  CHECK(back.u == plan.u);
  CHECK(back.K == plan.K);
  CHECK(back.dt == doctest::Approx(plan.dt).epsilon(1e-12));
  std::string header;
  std::stringstream(text.str()) >> header;
  CHECK(header == "t,x,theta1,x_dot,theta1_dot,u,k0,k1,k2,k3");
}

TEST_CASE("plan: read_plan refuses another model's plan and bad numbers naming the place") {
  auto refused = [](const std::string& csv, int links, const std::string& expected) {
    std::istringstream in(csv);
    try {
      read_plan(in, links, 10, "plan.csv");
      FAIL("accepted: " << csv);
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      INFO(what);
      CHECK(what.rfind("plan.csv:", 0) == 0);
      CHECK(what.find(expected) != std::string::npos);
    }
  };
  const std::string header = "t,x,theta1,x_dot,theta1_dot,u,k0,k1,k2,k3\n";
  const std::string row0 = "0,0,3.14,0,0,1,1,2,3,4\n", row1 = "0.02,0,3.14,0,0,1,1,2,3,4\n";
  refused(header + row0 + row1, 2, "expected 14 columns");
  refused("", 1, "empty file");
  refused(header + row0, 1, "at least 2 rows");
  refused(header + row0 + "0.02,0,nan,0,0,1,1,2,3,4\n", 1,
          "plan.csv:3: theta1: 'nan' is not a finite number");
  refused(header + row0 + "0.02,0,3.14,0,0,1,1,2,3\n", 1,
          "plan.csv:3: expected 10 fields as in the header, got 9");
  refused(header + row0 + row1 + "0.05,0,3.14,0,0,1,1,2,3,4\n", 1, "off the sample grid");
  refused(header + row0 + "0,0,3.14,0,0,1,1,2,3,4\n", 1, ": t: must increase");
  std::istringstream ok(header + row0 + row1);
  CHECK(read_plan(ok, 1, 10, "plan.csv").rows() == 2);
}

TEST_CASE("simulate_sampled: each hold interval equals simulate with the held input") {
  // u_k = sin(k) held over [k dt, (k + 1) dt): the sampled loop and simulate() of the same
  // piecewise-constant input (InputSignal::held) agree; samples come once each, in order.
  const Model<double> model(bogdanov());
  const double dt = 0.05;
  std::vector<double> times, values;
  for (int k = 0; k < 40; ++k) {
    times.push_back(k * dt);
    values.push_back(3 * std::sin(k));
  }
  SimulationOptions so;
  so.t_end = 2.0;
  so.dt = 0.025;
  so.rtol = 1e-11;
  so.atol = 1e-12;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0(1) = 0.1;
  std::vector<double> seen, forces;
  const SimulationResult a = simulate_sampled(
      model, z0,
      [&](double t, const StateRef&) {
        return values[static_cast<std::size_t>(std::lround(t / dt))];
      },
      dt, so,
      [&](const Sample& s) {
        seen.push_back(s.t);
        forces.push_back(s.force);
      });
  const RecordedRun b = simulate(model, z0, InputSignal::held(times, values), so);
  CHECK(max_abs(a.z_final - b.result.z_final) < 1e-8);
  REQUIRE(seen.size() == 81);
  for (std::size_t j = 0; j < seen.size(); ++j) {
    CHECK(seen[j] == doctest::Approx(0.025 * static_cast<double>(j)).epsilon(1e-12));
    // The force in the row is the one in force from that time on (the held u of its interval).
    const std::size_t k = std::min<std::size_t>(j / 2, 39);
    CHECK(forces[j] == values[k]);
  }
}

TEST_CASE("input signal: held is piecewise constant on left-closed intervals") {
  const InputSignal u = InputSignal::held({0.0, 1.0, 2.0}, {5.0, -1.0, 2.0});
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  CHECK(u(-1.0, z) == 5.0);
  CHECK(u(0.0, z) == 5.0);
  CHECK(u(0.999, z) == 5.0);
  CHECK(u(1.0, z) == -1.0);
  CHECK(u(1.5, z) == -1.0);
  CHECK(u(2.0, z) == 2.0);
  CHECK(u(9.0, z) == 2.0);
  CHECK(u.breakpoints() == std::vector<double>{0.0, 1.0, 2.0});
  CHECK_THROWS_WITH_AS(InputSignal::held({0.0, 0.0}, {1.0, 2.0}),
                       doctest::Contains("table.times[1]"), InvalidArgument);
}

TEST_CASE("swingup: a problem without limits (the defaults) is solved") {
  // No u_max, no x_max (both +inf): the track terms must cost nothing, not 0 · inf = NaN.
  const Model<double> model(example_model(examples::swingup_examples()[0]));
  const TrajectoryProblem p = sideways_move();
  Rk4Discretization<> step(model, p.dt);
  const TrajectoryResult r = optimize_trajectory(step, 1, p);
  CHECK(r.converged);
  CHECK(r.final_state_error <= 1e-6);
  CHECK(r.constraint_violation == 0.0);
  CHECK(r.u.allFinite());
}

TEST_CASE("swingup: hold 0 still ends in one row of LQR at the target and hold < 0 is refused") {
  const examples::SwingupExample& ex = examples::swingup_examples()[0];
  const Model<double> model(example_model(ex));
  const TrajectoryProblem p = swingup_problem(model, ex);
  const Plan plan = plan_trajectory(model, p, {}, 0.0);
  REQUIRE(plan.rows() == plan.maneuver_rows + 1);
  CHECK(plan.z.col(plan.rows() - 1) == p.z_target);
  CHECK(plan.u(plan.rows() - 1) == p.u_target);
  CHECK(plan.K.row(plan.rows() - 1).norm() > 0);
  CHECK_THROWS_WITH_AS(plan_trajectory(model, p, {}, -1.0), doctest::Contains("hold: must be >= 0"),
                       InvalidArgument);
}

TEST_CASE("plan: read_plan reads CRLF - a byte order mark - blanks - subnormals and refuses bad cells") {
  const std::string header = "t,x,theta1,x_dot,theta1_dot,u,k0,k1,k2,k3";
  {
    std::istringstream in(header +
                          "\r\n0,0,1,0,0,1,1,2,3,4.9e-324\r\n\r\n0.5,0,1,0,0,1,1,2,3,4\r\n");
    const Plan p = read_plan(in, 1, 10, "plan.csv");
    CHECK(p.rows() == 2);
    CHECK(p.dt == 0.5);
    CHECK(p.K(0, 3) == 4.9e-324);
  }
  {  // csv.hpp's dialect: a UTF-8 byte order mark, blanks around cells, pi in a cell
    std::istringstream in("\xEF\xBB\xBF" + header +
                          "\n0, 0 ,1,0,0,1,1,2,3,pi\n0.5,0,1,0,0,1,1,2,3,4\n");
    const Plan p = read_plan(in, 1, 10, "plan.csv");
    CHECK(p.rows() == 2);
    CHECK(p.K(0, 3) == 3.14159265358979323846);
  }
  auto refused = [&](const std::string& row, const std::string& expected) {
    std::istringstream in(header + "\n0,0,1,0,0,1,1,2,3,4\n" + row + "\n");
    try {
      read_plan(in, 1, 10, "plan.csv");
      FAIL("accepted: " << row);
    } catch (const InvalidArgument& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(expected) != std::string::npos);
    }
  };
  refused("0.5,0,1,0,0,1,1,2,3,4,", ": expected 10 fields as in the header, got 11");
  refused("0.5,0x0,1,0,0,1,1,2,3,4", ": x: '0x0' is not a number");  // hexadecimal
  refused("0.5,0,1,0,0,1,1,2,3,1e", ": k3: '1e' is not a number");
  refused("0.5,0,,0,0,1,1,2,3,4", ": theta1: empty number in ''");
  refused("0.5,0,1,0,0,inf,1,2,3,4", ": u: 'inf' is not a finite number");
}
