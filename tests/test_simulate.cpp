// SPDX-License-Identifier: MIT
// The simulation API against closed forms: uniform motion, constant and pulsed force on the
// simplified model, linear feedback, small oscillations, acceleration input, energy
// conservation; plus sampling, stop conditions, errors and the CSV format.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/integration/simulate.hpp>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "support.hpp"

using namespace ipend;

namespace {

const Stepper all_steppers[] = {Stepper::dopri5, Stepper::rk4, Stepper::bulirsch_stoer};

SimulationOptions options(Stepper s, double t_end, double dt = 0.01) {
  SimulationOptions o;
  o.stepper = s;
  o.t_end = t_end;
  o.dt = dt;
  o.rtol = 1e-11;
  o.atol = 1e-12;
  o.step = 1e-3;
  return o;
}

Description single_rod() {
  Description d;
  d.cart.mass = 0.5;
  d.links = {test::rod(0.2, 0.5)};
  return d;
}

}  // namespace

TEST_CASE("simulate: samples at t0 + k dt and at t_end - state z = (q v)") {
  const Model<double> model(single_rod());
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    SimulationOptions o = options(s, 0.105, 0.01);
    o.t0 = 0.5;
    o.t_end = 0.605;
    const RecordedRun tr = simulate(model, Eigen::VectorXd::Zero(4), InputSignal::zero(), o);
    REQUIRE(tr.size() == 12);
    for (std::size_t k = 0; k < 11; ++k)
      CHECK(tr.t[k] == doctest::Approx(0.5 + 0.01 * k).epsilon(1e-14));
    CHECK(tr.t.back() == 0.605);
    CHECK(tr.result.t_final == 0.605);
    CHECK_FALSE(tr.result.stopped);
    CHECK(tr.result.samples == 12);
  }
}

TEST_CASE("simulate: a cart coasting under a hanging link moves uniformly - x = x0 + v0 t") {
  // At the downward equilibrium with no friction, ẋ = v0 exerts no force on the link.
  Description d = single_rod();
  d.frame.reference = Reference::bottom;
  const Model<double> model(d);
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    Eigen::VectorXd z0(4);
    z0 << 0.3, 0.0, -0.7, 0.0;
    const RecordedRun tr = simulate(model, z0, InputSignal::zero(), options(s, 2.0, 0.1));
    for (std::size_t k = 0; k < tr.size(); ++k) {
      CHECK(std::abs(tr.z[k](0) - (0.3 - 0.7 * tr.t[k])) < 1e-12);
      CHECK(std::abs(tr.z[k](1)) < 1e-12);
      CHECK(std::abs(tr.z[k](2) + 0.7) < 1e-12);
    }
  }
}

TEST_CASE("simulate: simplified model under a pulse - x is the double integral of F / total mass") {
  Description d = test::bogdanov();
  d.simplified = true;
  const Model<double> model(d);
  const double M = 1.5 + 0.5 + 0.75, A = 0.2, t1 = 0.1, t2 = 0.35;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0(1) = 0.05;  // the links move, the cart must not notice
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr =
        simulate(model, z0, InputSignal::pulse(A, t1, t2), options(s, 1.0, 0.01));
    for (std::size_t k = 0; k < tr.size(); ++k) {
      const double t = tr.t[k], a = A / M;
      const double tau = std::clamp(t - t1, 0.0, t2 - t1);
      const double x = 0.5 * a * tau * tau + (t > t2 ? a * (t2 - t1) * (t - t2) : 0.0);
      CHECK(std::abs(tr.z[k](0) - x) < 1e-12);
      CHECK(std::abs(tr.z[k](3) - a * tau) < 1e-12);
      CHECK(tr.force[k] == (t >= t1 && t < t2 ? A : 0.0));
    }
  }
}

TEST_CASE(
    "simulate: state feedback F = -k x - c x_dot on the simplified cart is a damped oscillator") {
  Description d = single_rod();
  d.simplified = true;
  const Model<double> model(d);
  const double M = 0.7, k = 7.0, c = 0.7;  // ζ = c / (2√(kM)) ≈ 0.158
  const InputSignal feedback([=](double, const StateRef& z) { return -k * z(0) - c * z(2); });
  const double wn = std::sqrt(k / M), zeta = c / (2.0 * std::sqrt(k * M));
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(4);
  z0(0) = 0.1;
  for (Stepper s : {Stepper::dopri5, Stepper::bulirsch_stoer}) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr = simulate(model, z0, feedback, options(s, 5.0, 0.05));
    for (std::size_t i = 0; i < tr.size(); ++i) {
      const double t = tr.t[i];
      const double x =
          0.1 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
      CHECK(std::abs(tr.z[i](0) - x) < 1e-9);
      CHECK(tr.force[i] == doctest::Approx(-k * tr.z[i](0) - c * tr.z[i](2)).epsilon(1e-14));
    }
  }
}

TEST_CASE("simulate: small oscillation on a fixed pivot has ω² = m g c / (J + m c²)") {
  // Acceleration input u = 0 holds the cart; a small swing about the downward equilibrium is
  // harmonic: the amplitude A = 1e-4 rad shifts the frequency by A²/16, a phase error of
  // ω t A²/16 ≤ 1.5e-8 rad over 3 s, so |θ − A cos ωt| ≤ 1.5e-12 + integration error.
  Description d = single_rod();
  d.input = Input::acceleration;
  d.frame.reference = Reference::bottom;
  d.links[0].damping = 0.0;
  const Model<double> model(d);
  const double m = 0.2, L = 0.5, c = L / 2, J = m * L * L / 12;
  const double w = std::sqrt(m * 9.81 * c / (J + m * c * c)), A = 1e-4;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(4);
  z0(1) = A;
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr = simulate(model, z0, InputSignal::zero(), options(s, 3.0, 0.05));
    for (std::size_t k = 0; k < tr.size(); ++k) {
      CHECK(std::abs(tr.z[k](1) - A * std::cos(w * tr.t[k])) < 3e-12);
      CHECK(tr.z[k](0) == 0.0);
    }
  }
}

TEST_CASE("simulate: acceleration input x_ddot = A sin(ωt) gives x = A/ω (t - sin(ωt)/ω)") {
  Description d = test::bogdanov();
  d.input = Input::acceleration;
  const Model<double> model(d);
  const double A = 0.3, f = 0.7, w = 2 * EIGEN_PI * f;
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr =
        simulate(model, Eigen::VectorXd::Zero(6), InputSignal::sine(A, f), options(s, 2.0, 0.1));
    for (std::size_t k = 0; k < tr.size(); ++k) {
      const double t = tr.t[k];
      CHECK(std::abs(tr.z[k](0) - A / w * (t - std::sin(w * t) / w)) < 1e-10);
    }
  }
}

TEST_CASE("inputs: pulse step sine table and function of time - values and breakpoints") {
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(4);
  const InputSignal pulse = InputSignal::pulse(0.2, 0.0, 0.1);
  CHECK(pulse(-1e-9, z) == 0.0);
  CHECK(pulse(0.0, z) == 0.2);
  CHECK(pulse(0.0999999, z) == 0.2);
  CHECK(pulse(0.1, z) == 0.0);
  CHECK(pulse.breakpoints() == std::vector<double>{0.0, 0.1});
  const InputSignal step = InputSignal::step(-2.0, 1.5);
  CHECK(step(1.4999, z) == 0.0);
  CHECK(step(1.5, z) == -2.0);
  CHECK(step.breakpoints() == std::vector<double>{1.5});
  const InputSignal sine = InputSignal::sine(3.0, 0.5);
  CHECK(sine(0.5, z) == doctest::Approx(3.0));  // sin(π/2)
  CHECK(sine.breakpoints().empty());
  const InputSignal table = InputSignal::table({0.0, 1.0, 3.0}, {1.0, 3.0, -1.0});
  CHECK(table(-5.0, z) == 1.0);
  CHECK(table(0.5, z) == doctest::Approx(2.0));
  CHECK(table(2.0, z) == doctest::Approx(1.0));
  CHECK(table(9.0, z) == -1.0);
  CHECK(table.breakpoints() == std::vector<double>{0.0, 1.0, 3.0});
  const InputSignal of_time = InputSignal::of_time([](double t) { return t * t; }, {2.0});
  CHECK(of_time(3.0, z) == 9.0);
  CHECK(InputSignal::zero()(1.0, z) == 0.0);
  CHECK_THROWS_WITH_AS(InputSignal::pulse(1.0, 0.5, 0.5), doctest::Contains("pulse.t_end"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(InputSignal::table({0.0, 0.0}, {1.0, 2.0}),
                       doctest::Contains("table.times[1]"), InvalidArgument);
  CHECK_THROWS_WITH_AS(InputSignal::table({0.0}, {1.0, 2.0}), doctest::Contains("table"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(InputSignal::sine(NAN, 1.0), doctest::Contains("sine.amplitude"),
                       InvalidArgument);
  CHECK(parse_stepper("rk4") == Stepper::rk4);
  CHECK_THROWS_WITH_AS(parse_stepper("euler"), doctest::Contains("unknown value 'euler'"),
                       InvalidArgument);
}

TEST_CASE("simulate: a piecewise-linear force table on the simplified model - x by hand") {
  // F ramps 0 → 1 N over [0, 1] s, then holds: v = t²/(2M), x = t³/(6M) on [0, 1].
  Description d = single_rod();
  d.simplified = true;
  const Model<double> model(d);
  const double M = 0.7;
  const InputSignal ramp = InputSignal::table({0.0, 1.0}, {0.0, 1.0});
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr = simulate(model, Eigen::VectorXd::Zero(4), ramp, options(s, 2.0, 0.25));
    for (std::size_t k = 0; k < tr.size(); ++k) {
      const double t = tr.t[k];
      const double x =
          t <= 1 ? t * t * t / (6 * M) : (1.0 / 6 + 0.5 * (t - 1) + 0.5 * (t - 1) * (t - 1)) / M;
      CHECK(std::abs(tr.z[k](0) - x) < 1e-12);
    }
  }
}

TEST_CASE("simulate: a stop predicate ends the run at the first sample beyond the rail") {
  Description d = single_rod();
  d.simplified = true;
  const Model<double> model(d);
  SimulationOptions o = options(Stepper::dopri5, 10.0, 0.01);
  o.stop = [](double, const StateRef& z) { return std::abs(z(0)) > 0.5; };
  // x = t²/(2·0.7) passes 0.5 m at t = √0.7 ≈ 0.8367 s: the first sample beyond is t = 0.84.
  const RecordedRun tr = simulate(model, Eigen::VectorXd::Zero(4), InputSignal::step(1.0, 0.0), o);
  CHECK(tr.result.stopped);
  CHECK(tr.result.t_final == doctest::Approx(0.84));
  CHECK(tr.t.back() == doctest::Approx(0.84));
  CHECK(tr.z.back()(0) > 0.5);
  CHECK(tr.z[tr.size() - 2](0) <= 0.5);
}

TEST_CASE("simulate: bad arguments name the option - a run that cannot go on throws - not hangs") {
  const Model<double> model(single_rod());
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(4);
  auto run = [&](const SimulationOptions& o, const InputSignal& u = InputSignal()) {
    return simulate(model, z0, u, o);
  };
  SimulationOptions o;
  o.t_end = 0.0;
  CHECK_THROWS_WITH_AS(run(o), doctest::Contains("t_end: must be > t0"), InvalidArgument);
  o = SimulationOptions{};
  o.dt = 0.0;
  CHECK_THROWS_WITH_AS(run(o), doctest::Contains("dt: must be > 0"), InvalidArgument);
  o = SimulationOptions{};
  o.dt = 1e-300;
  CHECK_THROWS_WITH_AS(run(o), doctest::Contains("dt: gives more than 1e12 samples"),
                       InvalidArgument);
  o = SimulationOptions{};
  o.rtol = -1e-6;
  CHECK_THROWS_WITH_AS(run(o), doctest::Contains("rtol: must be >= 0"), InvalidArgument);
  o = SimulationOptions{};
  o.stepper = Stepper::rk4;
  o.step = NAN;
  CHECK_THROWS_WITH_AS(run(o), doctest::Contains("step: must be > 0"), InvalidArgument);
  CHECK_THROWS_WITH_AS(
      simulate(model, Eigen::VectorXd::Zero(3), InputSignal(), SimulationOptions{}),
      doctest::Contains("z0: expected 4 entries"), InvalidArgument);
  Eigen::VectorXd bad = z0;
  bad(2) = INFINITY;
  CHECK_THROWS_WITH_AS(simulate(model, bad, InputSignal(), SimulationOptions{}),
                       doctest::Contains("z0[2]: must be finite"), InvalidArgument);

  o = SimulationOptions{};
  o.t_end = 1.0;
  const InputSignal nan_after([](double t, const StateRef&) { return t < 0.5 ? 0.0 : NAN; });
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    o.stepper = s;
    CHECK_THROWS_WITH_AS(run(o, nan_after), doctest::Contains("input is not finite"),
                         SimulationError);
    // F = 1/(0.5 − t)² drives the cart to infinity at t = 0.5: a clear error, whichever check
    // sees it first (non-finite state, step-size underflow, step budget).
    o.max_steps = 200000;
    const InputSignal blow_up(
        [](double t, const StateRef&) { return 1.0 / ((0.5 - t) * (0.5 - t)); });
    CHECK_THROWS_AS(run(o, blow_up), SimulationError);
    o.max_steps = 5;
    if (s == Stepper::rk4)  // rk4 knows its step count before it starts
      CHECK_THROWS_WITH_AS(
          run(o), "step: gives more than max_steps = 5 rk4 steps over [t0, t_end], got 0.001",
          InvalidArgument);
    else
      CHECK_THROWS_WITH_AS(run(o), doctest::Contains("no progress"), SimulationError);
    o.max_steps = SimulationOptions{}.max_steps;
  }
}

TEST_CASE("csv: header row - one row per sample - numbers read back exactly") {
  const Model<double> model(test::bogdanov());
  CHECK(csv_columns(2) == std::vector<std::string>{"t", "x", "theta1", "theta2", "x_dot",
                                                   "theta1_dot", "theta2_dot", "force", "kinetic",
                                                   "potential"});
  std::ostringstream out;
  const CsvWriter csv(out, model.links());
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0(1) = 0.1;
  const SimulationOptions o = options(Stepper::dopri5, 0.5, 0.1);
  const InputSignal u = InputSignal::pulse(0.2, 0.0, 0.1);
  simulate(model, z0, u, o, [&](const Sample& s) { csv(s); });
  const RecordedRun tr = simulate(model, z0, u, o);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  CHECK(line == "t,x,theta1,theta2,x_dot,theta1_dot,theta2_dot,force,kinetic,potential");
  std::size_t k = 0;
  for (; std::getline(in, line); ++k) {
    REQUIRE(k < tr.size());
    std::vector<double> row;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(std::stod(cell));
    REQUIRE(row.size() == 10);
    CHECK(row[0] == tr.t[k]);
    for (int i = 0; i < 6; ++i) CHECK(row[static_cast<std::size_t>(i + 1)] == tr.z[k](i));
    CHECK(row[7] == tr.force[k]);
    CHECK(row[8] == tr.kinetic[k]);
    CHECK(row[9] == tr.potential[k]);
  }
  CHECK(k == tr.size());
  CHECK(k == 6);
}

TEST_CASE("simulate: energy and power balance of the complete model - any stepper") {
  // d(T + V)/dt = F ẋ − 2D: with cart friction only, E(t) − E(0) = ∫F ẋ dt − ∫δ0 ẋ² dt; the
  // integrals are accumulated with the trapezoid rule on a fine sample grid.
  Description d = test::bogdanov();
  d.cart.damping = 0.4;
  const Model<double> model(d);
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0(1) = 0.2;
  const InputSignal u = InputSignal::sine(0.5, 1.0);
  for (Stepper s : all_steppers) {
    CAPTURE(std::string(to_string(s)));
    const RecordedRun tr = simulate(model, z0, u, options(s, 2.0, 1e-3));
    double work = 0.0;
    for (std::size_t k = 1; k < tr.size(); ++k) {
      const double h = tr.t[k] - tr.t[k - 1];
      auto p = [&](std::size_t j) {
        return tr.force[j] * tr.z[j](3) - 0.4 * tr.z[j](3) * tr.z[j](3);
      };
      work += 0.5 * h * (p(k) + p(k - 1));
    }
    CHECK(std::abs(tr.energy(tr.size() - 1) - tr.energy(0) - work) < 1e-6);
  }
}

TEST_CASE("simulate: energy drift of the frictionless and unforced double pendulum over 30 s") {
  // Bogdanov's double pendulum from (0, 0.3, -0.2) at rest: E = T + V is conserved exactly.
  const Model<double> model(test::bogdanov());
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0 << 0.0, 0.3, -0.2, 0.0, 0.0, 0.0;
  SimulationOptions o = options(Stepper::dopri5, 30.0, 0.01);
  o.rtol = 1e-12;
  o.atol = 1e-12;
  const RecordedRun dopri5 = simulate(model, z0, InputSignal(), o);
  MESSAGE("dopri5 rtol = atol = 1e-12: max |dE|/E0 = " << dopri5.max_relative_energy_drift()
                                                       << ", steps " << dopri5.result.steps);
  CHECK(dopri5.max_relative_energy_drift() <= 1e-9);
  o.stepper = Stepper::bulirsch_stoer;
  const RecordedRun bs = simulate(model, z0, InputSignal(), o);
  MESSAGE("bulirsch_stoer rtol = atol = 1e-12: max |dE|/E0 = " << bs.max_relative_energy_drift()
                                                               << ", steps " << bs.result.steps);
  CHECK(bs.max_relative_energy_drift() <= 1e-9);
  o.stepper = Stepper::rk4;
  o.step = 1e-3;
  const RecordedRun rk4 = simulate(model, z0, InputSignal(), o);
  MESSAGE("rk4 step 1e-3: max |dE|/E0 = " << rk4.max_relative_energy_drift());
  CHECK(rk4.max_relative_energy_drift() <= 1e-5);
}

TEST_CASE("simulate: a compile-time link count gives the run-time model's trajectory") {
  const Description d = test::chain(3, 7);
  const Model<double> dyn(d);
  const Model<double, 3> fixed(d);
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(8);
  z0(2) = 0.4;
  const SimulationOptions o = options(Stepper::dopri5, 1.0, 0.1);
  const RecordedRun a = simulate(dyn, z0, InputSignal::pulse(0.2, 0.0, 0.1), o);
  const RecordedRun b = simulate(fixed, z0, InputSignal::pulse(0.2, 0.0, 0.1), o);
  REQUIRE(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) IPEND_CHECK_CLOSE(a.z[k], b.z[k], 1e-12, 1e-10);
}

TEST_CASE("cli: ipend simulate writes the CSV to stdout - bad arguments give one line and exit 2") {
#ifdef IPEND_CLI
  // test::ipend_cli: the exit code, or -1 when the CLI did not exit normally (WIFEXITED).
  const auto run_cli = [](const std::string& args, std::string& out, std::string& err) {
    const test::Result r = test::ipend_cli(args);
    out = r.out;
    err = r.err;
    return r.code;
  };
  const std::filesystem::path model = test::temp_path("single.json");
  {
    std::ofstream f(model);
    f << R"({"simplified": true, "cart": {"mass": 0.5}, "links": [{"mass": 0.2, "length": 0.5}]})";
  }
  std::string out, err;
  // Simplified cart under a 0.7 N step: x = t²/2 (m0 + m1 = 0.7 kg), x(0.5) = 0.125 m.
  REQUIRE(run_cli("simulate '" + model.string() + "' --t-end 0.5 --dt 0.25 --step 0.7,0 -q", out,
                  err) == 0);
  std::istringstream lines(out);
  std::string line;
  std::getline(lines, line);
  CHECK(line == "t,x,theta1,x_dot,theta1_dot,force,kinetic,potential");
  std::vector<std::string> rows;
  while (std::getline(lines, line)) rows.push_back(line);
  REQUIRE(rows.size() == 3);
  CHECK(std::stod(rows[2].substr(rows[2].find(',') + 1)) == doctest::Approx(0.125).epsilon(1e-12));
  CHECK(err.empty());
  for (const std::string& bad :
       {std::string("--t-end 0"), std::string("--t-end 1 --dt -1"),
        std::string("--t-end 1 --stepper euler"), std::string("--t-end 1 --q0 1,2,3"),
        std::string("--t-end 1 --pulse 1,2"), std::string("--t-end 1 --pulse 1,0.5,0.2"),
        std::string("--dt 0.1")}) {
    CAPTURE(bad);
    CHECK(run_cli("simulate '" + model.string() + "' " + bad, out, err) == 2);
    CHECK(out.empty());
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    CHECK(err.rfind("ipend: ", 0) == 0);
  }
  CHECK(run_cli("simulate /nonexistent.json --t-end 1", out, err) == 2);
  CHECK(err.find("/nonexistent.json: cannot open") != std::string::npos);
  std::filesystem::remove(model);
#else
  test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
#endif
}
