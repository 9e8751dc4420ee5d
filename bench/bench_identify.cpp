// SPDX-License-Identifier: MIT
// Identification benchmark (docs/IDENTIFY.md): ipend::identify of every mass, CoG, inertia and
// friction field of a double and a triple pendulum with Coulomb friction, from 3 runs × 20 s at
// 1 kHz (16 384-count encoders, no rates), and as the baseline of the same run one RK4
// simulation over the same samples (the work of replaying the data once). bench/run.sh prints
// the ratio.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ipend/estimation/identify.hpp>
#include <string>
#include <vector>

namespace {

ipend::Description truth(int links) {
  ipend::Description d;
  d.cart.mass = 1.2;
  d.cart.damping = 0.8;
  d.cart.coulomb = 0.6;
  d.coulomb_velocity = 0.05;
  for (int i = 0; i < links; ++i) {
    ipend::LinkSpec l = ipend::rod(0.4 - 0.05 * i, 0.45 - 0.05 * i, 0.01);
    l.com = 0.45 * l.length;
    l.inertia = l.mass * l.length * l.length / 10.0;
    l.coulomb = 0.004;
    d.links.push_back(l);
  }
  return d;
}

double force(double t, int run) {
  const double periods[] = {5.0, 2.3, 1.3, 0.7};
  double u = 0.0;
  for (int k = 0; k < 4; ++k) u += 6.0 / (k + 1) * std::sin(6.283185307179586 * t / periods[k] + 1.7 * k + run);
  return u;
}

/// 3 runs × 20 s at 1 kHz: RK4 at 4 substeps per sample, positions quantized, no rates.
std::vector<ipend::MeasuredRun> runs(const ipend::Model<double>& model) {
  const int nv = model.nv(), samples = 20001;
  const double dt = 1e-3, dtheta = 6.283185307179586 / 16384;
  ipend::StepData<double> sd(model);
  std::vector<ipend::MeasuredRun> out;
  for (int r = 0; r < 3; ++r) {
    ipend::MeasuredRun run;
    run.name = "run" + std::to_string(r);
    run.q.resize(samples, nv);
    run.u.resize(samples);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * nv);
    z(1) = 0.3 * r;
    for (int k = 0; k < samples; ++k) {
      const double t = k * dt;
      run.t.push_back(t);
      run.q(k, 0) = 1e-5 * std::round(z(0) / 1e-5);
      for (int c = 1; c < nv; ++c) run.q(k, c) = dtheta * std::round(z(c) / dtheta);
      run.u(k) = force(t, r);
      for (int s = 0; s < 4; ++s) z = ipend::rk4_step(model, sd, z, force(t + s * dt / 4, r), dt / 4);
    }
    out.push_back(run);
  }
  return out;
}

const std::vector<std::string> fields{"cart.mass",       "cart.damping",    "cart.coulomb",
                                      "links.*.mass",    "links.*.com",     "links.*.inertia",
                                      "links.*.damping", "links.*.coulomb"};

void identify(benchmark::State& state, int links, bool output_error) {
  const ipend::Description d = truth(links);
  const std::vector<ipend::MeasuredRun> data = runs(ipend::Model<double>(d));
  ipend::Description start = d;
  int k = 0;
  for (const std::string& p : ipend::expand_fit_fields(d, fields))
    *ipend::detail::field_pointer(start, p) *= k++ % 2 ? 0.7 : 1.3;
  ipend::IdentifyResult r;
  ipend::IdentifyOptions o;
  o.output_error = output_error;
  for (auto _ : state) {
    r = ipend::identify(start, data, fields, o);
    benchmark::DoNotOptimize(r.iterations);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["output_iterations"] = r.output_iterations;
  state.counters["held"] = static_cast<double>(r.unidentifiable.size());
  state.counters["output_rms_theta1"] = r.runs[0].output_rms[1];
}

/// One RK4 step per sample interval over the 3 × 20 000 intervals of the data.
void replay(benchmark::State& state, int links) {
  const ipend::Model<double> model(truth(links));
  ipend::StepData<double> sd(model);
  for (auto _ : state) {
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 20000; ++k) z = ipend::rk4_step(model, sd, z, force(k * 1e-3, r), 1e-3);
    benchmark::DoNotOptimize(z.data());
  }
}

const int registered = [] {
  for (int n : {2, 3}) {
    const std::string name = n == 2 ? "double" : "triple";
    benchmark::RegisterBenchmark(("identify/" + name).c_str(), [n](benchmark::State& s) { identify(s, n, true); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("identify/" + name + "/equation_error").c_str(),
                                 [n](benchmark::State& s) { identify(s, n, false); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("identify/" + name + "/replay").c_str(),
                                 [n](benchmark::State& s) { replay(s, n); })
        ->Unit(benchmark::kMillisecond);
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
