// SPDX-License-Identifier: MIT
// control/closed_loops.hpp, the sweeps' kernel: against simulate_sampled (Odeint's rk4, the
// controller called through std::function, one run at a time), row independence, the rail,
// divergence and the argument checks.
#include <ipend/control/closed_loops.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/control/lqr.hpp>
#include <ipend/integration/simulate.hpp>
#include <limits>
#include <vector>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// examples/models/single.json: m0 0.5, δ0 0.5; m1 0.2, L1 0.5, δ1 0.005.
Description loops_cart_pole() {
  Description s;
  s.cart.mass = 0.5;
  s.cart.damping = 0.5;
  s.links = {rod(0.2, 0.5, 0.005)};
  return s;
}

/// The discrete LQR about upright (z* = 0) for a hold at Ts, Q = diag(10, 100…, 1…), r = 0.1, as a
/// one-row plan bounded by u_max.
Plan loops_lqr_plan(const Model<double>& model, double Ts, double u_max) {
  const int nz = 2 * model.nv();
  const Linearization<double> lin = linearize(model, Eigen::VectorXd::Zero(model.nv()));
  const DiscreteSystem<double> d = c2d(lin, Ts);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(nz);  // x 10, angles 100, rates 1; r = 0.1
  w(0) = 10.0;
  w.segment(1, model.links()).setConstant(100.0);
  const Lqr<double> l = dlqr(d.A, d.B, Eigen::MatrixXd(w.asDiagonal()), Eigen::MatrixXd::Constant(1, 1, 0.1));
  Plan p;
  p.dt = Ts;
  p.u_max = u_max;
  p.links = model.links();
  p.maneuver_rows = 1;
  p.z = Eigen::VectorXd::Zero(nz);
  p.u = Eigen::VectorXd::Zero(1);
  p.K = l.K;
  return p;
}

/// The loop's outcome from simulate_sampled: the same controller samples and hold, Odeint's rk4
/// with steps ≤ h, a sample at every step (dt = h divides the period), peak |x| and |u| over them.
LoopOutcome loops_reference(const Model<double>& model, const Plan& plan, const LoopCriteria& c,
                              const Eigen::VectorXd& z0) {
  LoopOutcome o;
  o.peak_x = std::abs(z0(0));
  SimulationOptions opt;
  opt.t0 = plan.t0;
  opt.t_end = c.t_end;
  opt.stepper = Stepper::rk4;
  opt.step = c.step;
  opt.dt = c.step;
  bool left = false;
  opt.stop = [&](double, const StateRef& z) { return left = std::abs(z(0)) > c.rail; };
  const SimulationResult r = simulate_sampled(
      model, z0,
      [&](double t, const StateRef& z) {
        const double u = plan.control(t, z);
        o.peak_u = std::max(o.peak_u, std::abs(u));
        return u;
      },
      plan.dt, opt, [&](const Sample& s) { o.peak_x = std::max(o.peak_x, std::abs(s.z(0))); });
  o.final_error = wrapped_error_norm(r.z_final, c.target, model.links());
  o.success = !left && o.final_error <= c.tol;
  return o;
}

}  // namespace

TEST_CASE("closed loops: LQR rows agree with simulate_sampled on rk4 - single and double") {
  for (const Description& d : {loops_cart_pole(), bogdanov()}) {
    const Model<double> model(d);
    const int nz = 2 * model.nv();
    const Plan plan = loops_lqr_plan(model, 0.01, 40.0);
    LoopCriteria c;
    c.t_end = 5.0;
    c.step = 2.5e-3;  // four steps per controller sample
    c.tol = 0.01;
    c.rail = 1.0;  // a lost run ends at the rail, before chaos amplifies the rounding differences
    c.target = Eigen::VectorXd::Zero(nz);
    // Offsets of θ1 from small (recovered) to large (lost or saturated).
    std::vector<double> z0;
    const std::vector<double> offsets{0.02, -0.1, 0.3, 0.6, 1.2, 2.5};
    for (double a : offsets) {
      Eigen::VectorXd z = Eigen::VectorXd::Zero(nz);
      z(1) = a;
      z0.insert(z0.end(), z.data(), z.data() + nz);
    }
    const Eigen::Index rows = static_cast<Eigen::Index>(offsets.size());
    std::vector<LoopOutcome> out(offsets.size());
    ClosedLoops<> loops(model, rows);
    loops.run(plan, c, z0.data(), rows, out.data());
    int succeeded = 0;
    for (Eigen::Index r = 0; r < rows; ++r) {
      const LoopOutcome ref =
          loops_reference(model, plan, c, Eigen::Map<const Eigen::VectorXd>(z0.data() + r * nz, nz));
      INFO("links " << model.links() << ", theta1(0) = " << offsets[static_cast<std::size_t>(r)]);
      CHECK(out[static_cast<std::size_t>(r)].success == ref.success);
      CHECK(close(out[static_cast<std::size_t>(r)].final_error, ref.final_error, 1e-9, 1e-9));
      CHECK(close(out[static_cast<std::size_t>(r)].peak_u, ref.peak_u, 1e-9, 1e-9));
      CHECK(close(out[static_cast<std::size_t>(r)].peak_x, ref.peak_x, 1e-9, 1e-9));
      succeeded += out[static_cast<std::size_t>(r)].success;
    }
    // Both outcomes occur, so the comparison covers each.
    CHECK(succeeded >= 1);
    CHECK(succeeded < rows);
  }
}

TEST_CASE("closed loops: every row gets the same bits alone and among others - 1 2 and 3 links") {
  for (int n = 1; n <= 3; ++n) {
    const Description d = chain(n, 7);
    const int nz = 2 * (n + 1);
    const auto check = [&](const auto& model) {
      const Plan plan = loops_lqr_plan(Model<double>(d), 0.02, 15.0);
      LoopCriteria c;
      c.t_end = 1.0;
      c.step = 5e-3;
      c.target = Eigen::VectorXd::Zero(nz);
      c.rail = 0.5;
      std::mt19937 rng(3);
      const int rows = 11;  // not a multiple of the lane width
      std::vector<double> z0;
      for (int r = 0; r < rows; ++r) {
        const Eigen::VectorXd z = random_vector(nz, 0.4 + 0.2 * r, rng);
        z0.insert(z0.end(), z.data(), z.data() + nz);
      }
      std::vector<LoopOutcome> together(rows), alone(1);
      using M = std::decay_t<decltype(model)>;
      ClosedLoops<M::Links> loops(model, rows);
      loops.run(plan, c, z0.data(), rows, together.data());
      int ended_early = 0;
      for (int r = 0; r < rows; ++r) {
        loops.run(plan, c, z0.data() + r * nz, 1, alone.data());
        INFO("links " << n << ", row " << r);
        CHECK(alone[0].success == together[static_cast<std::size_t>(r)].success);
        // Bit for bit (== on doubles, inf included).
        CHECK(alone[0].final_error == together[static_cast<std::size_t>(r)].final_error);
        CHECK(alone[0].peak_u == together[static_cast<std::size_t>(r)].peak_u);
        CHECK(alone[0].peak_x == together[static_cast<std::size_t>(r)].peak_x);
        ended_early += together[static_cast<std::size_t>(r)].peak_x > c.rail;
      }
      // Some rows leave the rail mid-run, so the compaction of the active rows is exercised.
      CHECK(ended_early >= 2);
    };
    if (n == 1) check(Model<double, 1>(d));
    if (n == 2) check(Model<double, 2>(d));
    check(Model<double>(d));
  }
}

TEST_CASE("closed loops: the rail ends a run and a diverging input is caught") {
  const Model<double> model(bogdanov());
  const int nz = 2 * model.nv();
  Plan plan = loops_lqr_plan(model, 0.01, std::numeric_limits<double>::infinity());
  LoopCriteria c;
  c.t_end = 5.0;
  c.target = Eigen::VectorXd::Zero(nz);
  c.rail = 0.05;
  // Recovering from θ1 = 0.2 moves the cart by more than 5 cm: the rail ends the run there.
  Eigen::VectorXd z = Eigen::VectorXd::Zero(nz);
  z(1) = 0.2;
  LoopOutcome o;
  ClosedLoops<> loops(model, 1);
  loops.run(plan, c, z.data(), 1, &o);
  CHECK_FALSE(o.success);
  CHECK(o.peak_x > c.rail);
  CHECK(o.peak_x < 2 * c.rail);  // ended at the first step beyond it
  CHECK(std::isfinite(o.final_error));
  // Without the rail the same start is recovered.
  c.rail = std::numeric_limits<double>::infinity();
  loops.run(plan, c, z.data(), 1, &o);
  CHECK(o.success);
  CHECK(o.final_error <= c.tol);
  // A gain that overflows the input: the run ends as diverged (final error +inf), no throw.
  plan.K *= 1e300;
  loops.run(plan, c, z.data(), 1, &o);
  CHECK_FALSE(o.success);
  CHECK(o.final_error == std::numeric_limits<double>::infinity());
}

TEST_CASE("closed loops: open loop (K = 0) matches simulate with no input") {
  const Model<double> model(chain(2, 5));
  const int nz = 2 * model.nv();
  Plan plan;
  plan.dt = 0.01;
  plan.links = 2;
  plan.z = Eigen::VectorXd::Zero(nz);
  plan.u = Eigen::VectorXd::Zero(1);
  plan.K = Eigen::MatrixXd::Zero(1, nz);
  LoopCriteria c;
  c.t_end = 1.5;
  c.step = 1e-3;
  c.target = Eigen::VectorXd::Zero(nz);
  c.target(1) = c.target(2) = 3.141592653589793;  // the downward rest
  Eigen::VectorXd z0 = c.target;
  z0(1) += 0.3;
  LoopOutcome o;
  ClosedLoops<> loops(model, 1);
  loops.run(plan, c, z0.data(), 1, &o);
  SimulationOptions opt;
  opt.t_end = c.t_end;
  opt.stepper = Stepper::rk4;
  opt.step = c.step;
  opt.dt = plan.dt;
  const SimulationResult r = simulate(model, z0, InputSignal(), opt, nullptr);
  CHECK(close(o.final_error, wrapped_error_norm(r.z_final, c.target, 2), 1e-10, 1e-10));
  CHECK(o.peak_u == 0.0);
  CHECK_FALSE(o.success);  // it swings on: 0.3 rad is far from rest after 1.5 s
  // Hanging at rest, the cart at 0.3 m moving back at 0.1 m/s (damped, it never gets further
  // out): the peak |x| is the initial one.
  Eigen::VectorXd back = c.target;
  back(0) = 0.3;
  back(3) = -0.1;
  loops.run(plan, c, back.data(), 1, &o);
  CHECK(o.peak_x == 0.3);
  // At rest one turn (and one the other way) from the downward rest: the same state, a success.
  for (double turn : {2.0, -2.0}) {
    Eigen::VectorXd around = c.target;
    around(1) += turn * 3.141592653589793;
    around(2) -= turn * 3.141592653589793;
    loops.run(plan, c, around.data(), 1, &o);
    CHECK(o.success);
    CHECK(o.final_error < 1e-12);
  }
}

TEST_CASE("closed loops: bad plans and criteria are refused naming the field") {
  const Model<double> model(bogdanov());
  const int nz = 2 * model.nv();
  const Plan good = loops_lqr_plan(model, 0.01, 10.0);
  LoopCriteria c;
  c.target = Eigen::VectorXd::Zero(nz);
  ClosedLoops<> loops(model, 2);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * nz);
  LoopOutcome out[2];
  const auto message = [&](const Plan& p, const LoopCriteria& cc, Eigen::Index rows = 1) {
    try {
      loops.run(p, cc, z.data(), rows, out);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Plan p = good;
  p.dt = 0;
  CHECK(message(p, c) == "plan.dt: must be > 0 and finite, got 0");
  p = good;
  p.u_max = -1;
  CHECK(message(p, c) == "plan.u_max: must be > 0 (inf: no bound), got -1");
  p = good;
  p.links = 3;
  CHECK(message(p, c) == "plan.links: the plan is for 3 links, the model has 2");
  p = good;
  p.K = Eigen::MatrixXd::Zero(1, nz - 1);
  CHECK(message(p, c) == "plan.K: expected 1 x 6 (rows by states), got 1 x 5");
  p = good;
  p.z(2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(message(p, c) == "plan.z: every entry must be finite");
  LoopCriteria b = c;
  b.t_end = -1;
  CHECK(message(good, b) == "t_end: must be > the start time 0, got -1");
  b = c;
  b.step = 1e-12;
  CHECK(message(good, b) == "step: gives more than 1e9 steps per run, got 1e-12");
  b = c;
  b.tol = -0.5;
  CHECK(message(good, b) == "tol: must be >= 0 and finite, got -0.5");
  b = c;
  b.rail = 0;
  CHECK(message(good, b) == "rail: must be > 0 (inf: none), got 0");
  b = c;
  b.target = Eigen::VectorXd::Zero(3);
  CHECK(message(good, b) == "target: expected 6 entries, got 3");
  CHECK(message(good, c, 3) == "rows: must be in [0, 2], got 3");
  Eigen::VectorXd bad = z;
  bad(nz + 1) = std::numeric_limits<double>::infinity();
  try {
    loops.run(good, c, bad.data(), 2, out);
    FAIL("no error");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()) == "z0: row 1 must be finite");
  }
}
