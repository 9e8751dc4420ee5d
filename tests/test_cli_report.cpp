// SPDX-License-Identifier: MIT
// The energy balance E(t) − E(t0) + dissipated − work of simulate (SimulationOptions::
// energy_balance) and `ipend simulate --report`: for a damped, forced run it is the integrator's
// error while the plain energy change is the physics; without friction and input both agree.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <ipend/integration/simulate.hpp>
#include <random>
#include <string>

#include "cli_runner.hpp"
#include "lagrangian.hpp"
#include "support.hpp"

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_report {

using namespace ipend;
using namespace ipend::test;

namespace {

/// max |E − E0| and max |E − E0 + dissipated − work| over the samples of a run.
struct Balance {
  double drift = 0.0, balance = 0.0, work = 0.0, dissipated = 0.0;
};

Balance run(const Description& d, const InputSignal& input, Stepper stepper, double tolerance) {
  const Model<double> model(d);
  SimulationOptions o;
  o.t_end = 5.0;
  o.dt = 0.01;
  o.stepper = stepper;
  o.rtol = o.atol = tolerance;
  o.step = 1e-3;
  o.energy_balance = true;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(2 * model.nv());
  z0(1) = 0.4;
  z0(model.nv() + 1) = 1.0;
  Balance b;
  double e0 = 0.0;
  bool first = true;
  simulate(model, z0, input, o, [&](const Sample& s) {
    const double e = s.kinetic + s.potential;
    if (first) e0 = e;
    first = false;
    b.drift = std::max(b.drift, std::abs(e - e0));
    b.balance = std::max(b.balance, std::abs(e - e0 + s.dissipated - s.work));
    b.work = s.work;
    b.dissipated = s.dissipated;
  });
  return b;
}

Description double_json() {
  return load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json");
}

}  // namespace

TEST_CASE("friction power is twice the Rayleigh function of the independent Lagrangian") {
  std::mt19937 rng(7);
  for (int n : {1, 2, 3})
    for (const Frame& frame : all_frames())
      for (Angles angles : {Angles::absolute, Angles::relative})
        for (Friction friction : {Friction::relative, Friction::absolute}) {
          Description d = chain(n, 5);
          d.frame = frame;
          d.angles = angles;
          d.friction = friction;
          const Model<double> model(d);
          const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng),
                                v = random_vector(n + 1, 2.0, rng);
          const double D = Lagrangian<double>{d}.dissipation(q, v);
          INFO("n = " << n << ", frame " << name(frame) << ", " << to_string(angles) << " angles, "
                      << to_string(friction) << " friction");
          CHECK(friction_power(model, v) == doctest::Approx(2 * D).epsilon(1e-13));
        }
}

TEST_CASE("energy balance of a damped forced run is the integrator error while E drifts") {
  const InputSignal sine = InputSignal::sine(0.5, 0.7);
  for (Stepper stepper : {Stepper::dopri5, Stepper::bulirsch_stoer, Stepper::rk4}) {
    CAPTURE(std::string(to_string(stepper)));
    const Balance b = run(double_json(), sine, stepper, 1e-10);
    // Friction and the input move energy in and out: E itself changes by tenths of a joule.
    CHECK(b.drift > 1e-2);
    CHECK(b.dissipated > 1e-2);
    CHECK(std::abs(b.work) > 1e-3);
    // What is left is the integration error (global: the local tolerance summed over the
    // steps), a millionth of the drift.
    MESSAGE(std::string(to_string(stepper))
            << ": max |E - E0| = " << b.drift << " J, balance " << b.balance << " J");
    CHECK(b.balance < 1e-6);
    CHECK(b.balance < 1e-6 * b.drift);
  }
  // Looser tolerances give a larger balance error: it measures the integrator.
  const Balance loose = run(double_json(), sine, Stepper::dopri5, 1e-5);
  const Balance tight = run(double_json(), sine, Stepper::dopri5, 1e-10);
  CHECK(loose.balance > 10 * tight.balance);
}

TEST_CASE("energy balance of a frictionless unforced run is the energy drift") {
  Description d = double_json();
  d.cart.damping = 0.0;
  for (LinkSpec& l : d.links) l.damping = 0.0;
  const Balance b = run(d, InputSignal::zero(), Stepper::dopri5, 1e-10);
  CHECK(b.work == 0.0);
  CHECK(b.dissipated == 0.0);
  CHECK(b.balance == b.drift);
}

#ifdef IPEND_CLI
TEST_CASE("cli: simulate --report gives the energy balance next to the energy change") {
  const std::string model = std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json";
  const Result r = ipend_cli("simulate " + quote(model) +
                             " --t-end 5 --q0 0,0.4,0 --sine 0.5,0.7 --rtol 1e-10 -q --report");
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const std::size_t change = r.err.find("max |E - E0| = "), balance = r.err.find("balance ");
  REQUIRE(change != std::string::npos);
  REQUIRE(balance != std::string::npos);
  const double drift = std::stod(r.err.substr(change + 15));
  const double error = std::stod(r.err.substr(r.err.find("= ", balance) + 2));
  CHECK(drift > 1e-2);
  CHECK(error < 1e-6);
  // The simplified model has no energy balance (the links do not act on the cart): said so.
  const std::string simplified = temp_path("simplified.json");
  std::ofstream(simplified)
      << R"({"simplified": true, "cart": {"mass": 0.5}, "links": [{"mass": 0.2, "length": 0.5}]})";
  const Result s = ipend_cli("simulate " + quote(simplified) + " --t-end 1 -q --report");
  REQUIRE(s.code == 0);
  CHECK(s.err.find("no energy balance") != std::string::npos);
  std::filesystem::remove(simplified);
}
#endif

}  // namespace ipend_test_cli_report
