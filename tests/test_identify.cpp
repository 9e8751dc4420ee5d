// SPDX-License-Identifier: MIT
// identify(): model-file fields fitted to recorded runs. The runs are simulated here from a known
// truth (RK4 at a quarter of the sample interval), sampled, quantized like encoders; the checks
// are against that truth, against the inverse dynamics of the truth on states the fit never saw,
// and against the 1/sqrt(N) law of the standard errors.
#include <ipend/estimation/identify.hpp>
#include <ipend/algorithm/forward_dynamics.hpp>
#include <ipend/io/run_csv.hpp>

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support.hpp"

namespace {

using namespace ipend;

/// A rich force: a sum of sines of periods 0.7 … 5 s with amplitude `a` [N], a run-dependent phase.
double rich_force(double t, double a, int run) {
  const double periods[] = {5.0, 2.3, 1.3, 0.7};
  double u = 0.0;
  for (int k = 0; k < 4; ++k) u += a / (k + 1) * std::sin(6.283185307179586 * t / periods[k] + 1.7 * k + run);
  return u;
}

/// Gaussian sensor noise on the recorded positions: standard deviations [m], [rad] and the seed.
struct SensorNoise {
  double x = 0.0, theta = 0.0;
  unsigned seed = 1;
};

/// A run of `model` from z0, sampled every dt for t_end, the force u(t); positions with `noise`
/// added, then quantized to steps of dx [m] and dtheta [rad] (0: exact) and, with `rates`, the
/// exact rates recorded too.
template <typename Input>
MeasuredRun sampled_run(const Model<double>& model, Eigen::VectorXd z, double dt, double t_end,
                        Input input, double dx, double dtheta, bool rates, const std::string& name,
                        const SensorNoise& noise = {}) {
  std::mt19937 rng(noise.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int nv = model.nv(), steps = static_cast<int>(std::round(t_end / dt));
  StepData<double> sd(model);
  MeasuredRun run;
  run.name = name;
  run.q.resize(steps + 1, nv);
  if (rates) run.v.resize(steps + 1, nv);
  run.u.resize(steps + 1);
  const auto quantize = [](double value, double step) {
    return step > 0.0 ? step * std::round(value / step) : value;
  };
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    run.t.push_back(t);
    for (int c = 0; c < nv; ++c) {
      const double sigma = c == 0 ? noise.x : noise.theta;
      run.q(k, c) = quantize(z(c) + (sigma > 0.0 ? sigma * gauss(rng) : 0.0), c == 0 ? dx : dtheta);
    }
    if (rates) run.v.row(k) = z.tail(nv).transpose();
    run.u(k) = input(t);
    for (int s = 0; s < 4; ++s) z = rk4_step(model, sd, z, input(t + s * dt / 4), dt / 4);
  }
  return run;
}

/// The truth of the recovery tests: a double pendulum with viscous and Coulomb friction on the
/// cart and both joints.
Description friction_truth() {
  Description d;
  d.cart.mass = 1.2;
  d.cart.damping = 0.8;
  d.cart.coulomb = 0.6;
  d.coulomb_velocity = 0.05;
  d.links = {rod(0.4, 0.45, 0.01), rod(0.3, 0.5, 0.008)};
  d.links[0].com = 0.2;
  d.links[0].inertia = 0.008;
  d.links[0].coulomb = 0.004;
  d.links[1].com = 0.27;
  d.links[1].inertia = 0.006;
  d.links[1].coulomb = 0.003;
  return d;
}

const std::vector<std::string> all_fields{"cart.mass",    "cart.damping",    "cart.coulomb",
                                          "links.*.mass", "links.*.com",     "links.*.inertia",
                                          "links.*.damping", "links.*.coulomb"};

/// `d` with the fields of `paths` 30 % off, alternately up and down.
Description perturbed(const Description& d, const std::vector<std::string>& paths) {
  Description s = d;
  int k = 0;
  for (const std::string& p : expand_fit_fields(d, paths)) *detail::field_pointer(s, p) *= k++ % 2 ? 0.7 : 1.3;
  return s;
}

/// `count` runs of the truth from different starts, sampled every dt: 16 384-count encoders,
/// 10 µm cart steps, optionally with sensor noise before the quantization.
std::vector<MeasuredRun> encoder_runs(const Description& truth, double t_end, double dt, int count = 3,
                                      SensorNoise noise = {}) {
  const Model<double> model(truth);
  std::vector<MeasuredRun> runs;
  for (int r = 0; r < count; ++r) {
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
    z(1) = 0.3 * (r % 5) - 0.6;
    runs.push_back(sampled_run(model, z, dt, t_end, [r](double t) { return rich_force(t, 6.0, r); },
                               1e-5, 6.283185307179586 / 16384, false, "run" + std::to_string(r),
                               noise));
    ++noise.seed;
  }
  return runs;
}

double field_value(const Description& d, const std::string& path) {
  Description copy = d;
  return *detail::field_pointer(copy, path);
}

}  // namespace

TEST_CASE("identify: exact positions and rates at 1 kHz - the equation error recovers every field to 0.2 % - the output error to 1.5 %") {
  const Description truth = friction_truth();
  const Model<double> model(truth);
  std::vector<MeasuredRun> runs;
  for (int r = 0; r < 2; ++r) {
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
    z(1) = 0.5 * r;
    runs.push_back(sampled_run(model, z, 1e-3, 6.0, [r](double t) { return rich_force(t, 5.0, r); },
                               0.0, 0.0, true, "exact" + std::to_string(r)));
  }
  const std::vector<std::string> fields{"cart.mass", "cart.damping", "cart.coulomb", "links.*.inertia",
                                        "links.*.damping", "links.*.coulomb"};
  const Description start = perturbed(truth, fields);
  // A short window: exact data, and Coulomb friction's quick force reversals, which a wide
  // window smooths (at h = 0.02 s the joints' c is 4 % off).
  // The output error's RK4 at the 1 ms sample interval (the runs were made at 0.25 ms) limits
  // it on exact data.
  IdentifyOptions options;
  options.rate_half_width = 0.004;
  // Under the sanitizers (about 20 times slower) the output-error step runs in the next test only.
  options.output_error = !IPEND_UNDER_ASAN;
  const IdentifyResult fit = identify(start, runs, fields, options);
  CHECK(fit.unidentifiable.empty());
  CHECK((fit.output_iterations > 0) == !IPEND_UNDER_ASAN);
  for (const FieldEstimate& f : fit.fields) {
    INFO(f.path << ": start " << f.start << ", equation error " << f.equation_error << ", output error "
                << f.value << ", truth " << field_value(truth, f.path));
    CHECK(f.identifiable);
    CHECK(ipend::test::close(f.equation_error, field_value(truth, f.path), 0.0, 2e-3));
    CHECK(ipend::test::close(f.value, field_value(truth, f.path), 0.0, 1.5e-2));
  }
  CHECK_FALSE(fit.estimated_rates);
  // The fitted model predicts the runs: the cart force's error is 0.1 % of its 5 N amplitude.
  for (const RunResidual& r : fit.runs) CHECK(r.equation_rms[0] < 5e-3);
}

TEST_CASE("identify: noisy quantized encoders without rates from 30 % off - qdd within 2 % and fields within 3 standard errors") {
  const Description truth = friction_truth();
  // Sensor noise of 20 µm on the cart and 2 counts (0.77 mrad) on the angles, then 10 µm and
  // 16 384-count quantization.
  SensorNoise noise;
  noise.x = 2e-5;
  noise.theta = 2 * 6.283185307179586 / 16384;
  const std::vector<MeasuredRun> runs = encoder_runs(truth, IPEND_UNDER_ASAN ? 3.0 : 20.0, 1e-3, 3, noise);
  const Description start = perturbed(truth, all_fields);
  const IdentifyResult fit = identify(start, runs, all_fields);
  CHECK(fit.estimated_rates);
  // Masses, CoGs and inertias (7 fields) enter through m, beta and alpha (5 numbers): 2 held
  // directions; the friction fields are all identifiable.
  CHECK(fit.unidentifiable.size() == 2);
  for (const FieldEstimate& f : fit.fields) {
    const double t = field_value(truth, f.path);
    INFO(f.path << ": start " << f.start << ", fitted " << f.value << " +- " << f.standard_error
                << ", truth " << t);
    if (f.path.find("damping") != std::string::npos || f.path.find("coulomb") != std::string::npos) {
      CHECK(f.identifiable);
      CHECK(f.standard_error > 0.0);
      // Under the sanitizers the runs are 3 s, too short for the noisy data's error bars to
      // be a 3-sigma statement (the optimized build checks them on 20 s runs).
      if (!IPEND_UNDER_ASAN) CHECK(std::abs(f.value - t) <= 3.0 * f.standard_error);
      MESSAGE(f.path << " " << f.value << " +- " << f.standard_error << " (truth " << t << ", "
                     << (f.value - t) / f.standard_error << " standard errors)");
    }
  }
  // The fitted and the true model's accelerations on states and forces no run visited.
  const Model<double> model_true(truth), model_fit(fit.model);
  Data<double> dt(model_true), df(model_fit);
  std::mt19937 rng(5);
  double worst_error = 0.0, largest = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = ipend::test::random_vector(3, 3.0, rng);
    const Eigen::VectorXd v = ipend::test::random_vector(3, 4.0, rng);
    const double u = ipend::test::random_vector(1, 8.0, rng)(0);
    const Eigen::VectorXd a = forward_dynamics(model_true, dt, q, v, u);
    const Eigen::VectorXd b = forward_dynamics(model_fit, df, q, v, u);
    worst_error = std::max(worst_error, (a - b).cwiseAbs().maxCoeff());
    largest = std::max(largest, a.cwiseAbs().maxCoeff());
  }
  MESSAGE("worst |qdd error| " << worst_error << " of max |qdd| " << largest);
  CHECK(worst_error < 0.02 * largest);
}

TEST_CASE("identify: 100 Hz encoder samples - the output error recovers the friction and the inertias to 3 %") {
  // At 100 Hz the rate window must span 3 samples each side (h = 0.04 s): the equation error is
  // then biased by the filter; the output-error step, which needs no rates but the segments'
  // initial ones, removes the bias.
  const Description truth = friction_truth();
  const std::vector<std::string> fields{"cart.damping", "cart.coulomb", "links.*.inertia", "links.*.damping"};
  const std::vector<MeasuredRun> runs = encoder_runs(truth, IPEND_UNDER_ASAN ? 6.0 : 20.0, 1e-2);
  IdentifyOptions options;
  options.rate_half_width = 0.04;
  const IdentifyResult fit = identify(perturbed(truth, fields), runs, fields, options);
  for (const FieldEstimate& f : fit.fields) {
    INFO(f.path << ": equation error " << f.equation_error << ", output error " << f.value << " +- "
                << f.standard_error << ", truth " << field_value(truth, f.path));
    CHECK(ipend::test::close(f.value, field_value(truth, f.path), 0.0, 0.03));
  }
}

TEST_CASE("identify: the equation error's standard errors shrink as 1 over the square root of the samples") {
  const Description truth = friction_truth();
  const std::vector<std::string> fields{"cart.damping", "cart.coulomb", "links.*.damping",
                                        "links.*.inertia"};
  const Description start = perturbed(truth, fields);
  // Runs of the same kind (the same input's sines at other phases, other starts): 2, then 8.
  const double t_end = IPEND_UNDER_ASAN ? 3.0 : 6.0;
  IdentifyOptions options;
  options.output_error = false;
  const IdentifyResult shorter = identify(start, encoder_runs(truth, t_end, 2e-3, 2), fields, options);
  const IdentifyResult longer = identify(start, encoder_runs(truth, t_end, 2e-3, 8), fields, options);
  for (std::size_t f = 0; f < shorter.fields.size(); ++f) {
    const double ratio = shorter.fields[f].standard_error / longer.fields[f].standard_error;
    INFO(shorter.fields[f].path << ": " << shorter.fields[f].standard_error << " -> "
                                << longer.fields[f].standard_error << " (ratio " << ratio << ", 4x the data)");
    CHECK(ratio > 1.4);
    CHECK(ratio < 2.9);
  }
}

TEST_CASE("identify: the output error's standard errors shrink as 1 over the square root of the samples on regular swings") {
  // The reported standard errors are the output-error step's, clustered by segment. On chaotic
  // runs a few segments dominate them (docs/IDENTIFY.md, "Known limits"); on regular swings about
  // the hanging state, with sensor noise, they follow 1/sqrt(N): 4x the data halves them.
  const Description truth = friction_truth();
  const Model<double> model(truth);
  const std::vector<std::string> fields{"cart.damping", "cart.coulomb", "links.*.damping"};
  // 10 s runs: 40 segments in the 2 runs, so the clustered errors' own scatter (about 1 / sqrt(2 *
  // 40)) leaves the ratio well inside the bounds. Under the sanitizers (about 20 times slower)
  // 1 s runs exercise the same code; the statistics are the optimized build's to check.
  const double t_end = IPEND_UNDER_ASAN ? 1.0 : 10.0;
  const auto hanging_runs = [&](int count) {
    std::vector<MeasuredRun> runs;
    SensorNoise noise;
    noise.x = 2e-5;
    noise.theta = 2 * 6.283185307179586 / 16384;
    for (int r = 0; r < count; ++r) {
      Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
      z(1) = 3.141592653589793 + 0.2 * (r % 3 - 1);
      z(2) = 3.141592653589793;
      noise.seed = 100 + static_cast<unsigned>(r);
      runs.push_back(sampled_run(model, z, 1e-3, t_end, [r](double t) { return rich_force(t, 2.0, r); },
                                 1e-5, 6.283185307179586 / 16384, false, "hang" + std::to_string(r), noise));
    }
    return runs;
  };
  const IdentifyResult shorter = identify(perturbed(truth, fields), hanging_runs(2), fields);
  const IdentifyResult longer = identify(perturbed(truth, fields), hanging_runs(8), fields);
  CHECK(shorter.output_iterations > 0);
  CHECK(longer.output_iterations > 0);
  for (std::size_t f = 0; f < shorter.fields.size(); ++f) {
    const double ratio = shorter.fields[f].standard_error / longer.fields[f].standard_error;
    const double t = field_value(truth, shorter.fields[f].path);
    MESSAGE(shorter.fields[f].path << ": " << shorter.fields[f].standard_error << " -> "
                                   << longer.fields[f].standard_error << " (ratio " << ratio
                                   << ", 4x the data); fitted " << longer.fields[f].value << " against "
                                   << t);
    CHECK(longer.fields[f].standard_error > 0.0);
    if (IPEND_UNDER_ASAN) continue;
    CHECK(ratio > 1.4);
    CHECK(ratio < 2.9);
    CHECK(std::abs(longer.fields[f].value - t) <= 3.0 * longer.fields[f].standard_error);
  }
}

TEST_CASE("identify: cart held - free swings of a double and a triple pendulum - the common scale is held and named") {
  for (int n : {2, 3}) {
    Description truth = ipend::test::chain(n, 40 + n);
    truth.input = Input::acceleration;
    const Model<double> model(truth);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
    for (int i = 1; i <= n; ++i) z(i) = 2.0 - 0.5 * i;
    std::vector<MeasuredRun> runs{sampled_run(model, z, 2e-3, IPEND_UNDER_ASAN ? 3.0 : 8.0,
                                              [](double) { return 0.0; }, 0.0, 0.0, false, "held")};
    std::vector<std::string> fields{"links.*.mass", "links.*.inertia", "links.*.damping"};
    IdentifyOptions options;
    options.rate_half_width = 0.01;
    options.output_error = false;  // what the data determine is the equation error's question
    const IdentifyResult fit = identify(perturbed(truth, fields), runs, fields, options);
    INFO(n << " links");
    // Scaling every mass, inertia and damping together changes no motion of a held cart.
    REQUIRE(fit.unidentifiable.size() == 1);
    for (int i = 1; i <= n; ++i)
      for (const char* f : {".mass", ".inertia", ".damping"})
        CHECK(fit.unidentifiable[0].find("links." + std::to_string(i) + f) != std::string::npos);
    // The fit is the truth up to that scale: every base parameter the link rows see (beta,
    // alpha, delta of the links) has the same ratio fitted / truth, to 2 % (the rate estimate's
    // error). The fields themselves need not: a link's J is a small part of its alpha.
    const Eigen::VectorXd p_true = base_parameters(model), p_fit = base_parameters(Model<double>(fit.model));
    const std::vector<std::string> names = base_parameter_names(n);
    const double s = p_fit(1) / p_true(1);
    CHECK(std::abs(s - 1.0) > 0.05);  // the start's scale stays: 30 % off, alternately
    for (int k = 1; k <= 3 * n + 1; ++k) {
      if (k == 2 * n + 1) continue;  // delta0, the cart's: not in the link rows
      INFO(names[static_cast<std::size_t>(k)] << ": fitted / truth " << p_fit(k) / p_true(k) << ", beta1's " << s);
      CHECK(ipend::test::close(p_fit(k) / p_true(k), s, 0.0, 0.02));
    }
  }
}

TEST_CASE("identify: what a run does not excite is held and named") {
  SUBCASE("Coulomb friction with v_c far above the rates is viscous friction") {
    Description truth = friction_truth();
    truth.coulomb_velocity = 1e4;
    truth.links[0].coulomb = 300.0;  // c tanh(w / v_c) = 0.03 w
    const std::vector<std::string> fields{"links.1.damping", "links.1.coulomb", "cart.damping"};
    IdentifyOptions options;
    options.output_error = !IPEND_UNDER_ASAN;  // held directions are the equation error's
    const IdentifyResult fit = identify(perturbed(truth, fields), encoder_runs(truth, 4.0, 2e-3), fields, options);
    REQUIRE(fit.unidentifiable.size() == 1);
    CHECK(fit.unidentifiable[0].find("links.1.damping") != std::string::npos);
    CHECK(fit.unidentifiable[0].find("links.1.coulomb") != std::string::npos);
    CHECK(fit.unidentifiable[0].find("cart.damping") == std::string::npos);
    CHECK(fit.fields[2].identifiable);
    CHECK_FALSE(fit.fields[0].identifiable);
    CHECK_FALSE(fit.fields[1].identifiable);
  }
  SUBCASE("a pendulum that never moves says nothing about its joint's friction") {
    const Description truth = friction_truth();
    const Model<double> model(truth);
    const Eigen::VectorXd rest = Eigen::VectorXd::Zero(2 * model.nv());
    Description down = truth;
    down.frame.reference = Reference::bottom;  // θ = 0 hangs down: the rest state is an equilibrium
    const Model<double> hanging(down);
    std::vector<MeasuredRun> runs{sampled_run(hanging, rest, 2e-3, 2.0, [](double) { return 0.0; },
                                              0.0, 0.0, false, "rest")};
    const std::vector<std::string> fields{"links.2.damping"};
    const IdentifyResult fit = identify(down, runs, fields);
    REQUIRE(fit.unidentifiable.size() == 1);
    CHECK(fit.unidentifiable[0] == "1 links.2.damping");
    CHECK_FALSE(fit.fields[0].identifiable);
    CHECK(fit.fields[0].value == down.links[1].damping);
  }
}

TEST_CASE("identify: bad input names the argument") {
  const Description truth = friction_truth();
  const Model<double> model(truth);
  const std::vector<MeasuredRun> runs = encoder_runs(truth, 1.0, 2e-3);
  const auto message = [&](const Description& d, std::vector<MeasuredRun> r,
                           const std::vector<std::string>& fields) {
    try {
      identify(d, r, fields);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  CHECK(message(truth, runs, {"cart.masss"}).rfind("fit: 'cart.masss' is not a fittable field", 0) == 0);
  CHECK(message(truth, runs, {"links.3.mass"}).rfind("fit: 'links.3.mass' is not a field of this model", 0) == 0);
  CHECK(message(truth, runs, {"links.1.weight.mass"}).find("has no weight") != std::string::npos);
  CHECK(message(truth, runs, {"cart.mass", "cart.mass"}) == "fit: 'cart.mass' is named twice");
  CHECK(message(truth, runs, {}) == "fit: names no field");
  CHECK(message(truth, runs, {"coulomb_velocity"}).find("is not a fittable field") != std::string::npos);
  Description held = truth;
  held.input = Input::acceleration;
  CHECK(message(held, runs, {"cart.mass"}).rfind("fit: 'cart.mass' has no effect", 0) == 0);
  Description simple = truth;
  simple.simplified = true;
  CHECK(message(simple, runs, {"cart.mass"}).rfind("model: the simplified model", 0) == 0);
  CHECK(message(truth, {}, {"cart.mass"}) == "runs: must hold at least 1 run, got 0");
  std::vector<MeasuredRun> bad = runs;
  bad[1].q(3, 1) = std::nan("");
  CHECK(message(truth, bad, {"cart.mass"}) == "run1: holds a value that is not finite");
  bad = runs;
  bad[0].t[4] = bad[0].t[3];
  CHECK(message(truth, bad, {"cart.mass"}) == "run0.t: must increase (sample 4)");
  bad = runs;
  bad[0].q.conservativeResize(Eigen::NoChange, 2);
  CHECK(message(truth, bad, {"cart.mass"}).rfind("run0.q: must be 501 x 3", 0) == 0);
  bad = runs;
  bad[0].t.resize(1);
  bad[0].q.conservativeResize(1, Eigen::NoChange);
  bad[0].u.conservativeResize(1);
  CHECK(message(truth, bad, {"cart.mass"}).rfind("run0: has 1 sample", 0) == 0);
}

TEST_CASE("read_measured_run: columns by name - unwrapped angles - input - errors name the line") {
  const double pi = 3.14159265358979323846;
  std::ostringstream csv;
  csv << "\xEF\xBB\xBF" << "force,theta1,note,t,x\r\n";
  for (int k = 0; k < 5; ++k) {
    const double angle = std::remainder(2.5 * k, 2 * pi);  // wraps at ±π from k = 2 on
    csv << 0.5 * k << "," << ipend::format_number(angle) << ",7," << 0.1 * k << "," << -k << "\r\n";
  }
  std::istringstream in(csv.str());
  const MeasuredRun run = read_measured_run(in, "r.csv", 1, RunInput::force);
  REQUIRE(run.t.size() == 5);
  for (int k = 0; k < 5; ++k) {
    CHECK(run.q(k, 0) == -k);
    CHECK(std::abs(run.q(k, 1) - 2.5 * k) < 1e-12);
    CHECK(run.u(k) == 0.5 * k);
  }
  CHECK(run.v.cols() == 0);
  const auto error = [](const std::string& text, RunInput input) {
    std::istringstream s(text);
    try {
      read_measured_run(s, "r.csv", 1, input);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  CHECK(error("t,x,theta1\n0,0,0\n", RunInput::force).rfind("r.csv: no input column force (or u)", 0) == 0);
  CHECK(error("t,x,theta1,u\n0,0,0,1\n", RunInput::acceleration) == "no exception");
  CHECK(error("t,x,theta1,x_dot,force\n0,0,0,0,1\n", RunInput::force) ==
        "r.csv: has 1 of the 2 rate columns but no theta1_dot (give x_dot, theta1_dot, ... all or none)");
  CHECK(error("t,x,theta1,force\n0,0,0,1\n0.1,0,nan,1\n", RunInput::force).rfind("r.csv:3: theta1:", 0) == 0);
  CHECK(error("t,x,theta1,force\n0,0,0,1\n0,0,0,1\n", RunInput::force) ==
        "r.csv:3: t: must be greater than the previous time 0, got 0");
  CHECK(error("t,x,force\n0,0,1\n", RunInput::force).rfind("r.csv: no column theta1", 0) == 0);
  CHECK(error("t,x,theta1,theta2,force\n0,0,0,0,1\n", RunInput::force).rfind("r.csv: expected 1 angle columns", 0) == 0);
}
