// SPDX-License-Identifier: MIT
// The kernels bench/compare.sh times for two versions of the library in one run: forward
// dynamics (the baseline of every ratio), the ABA, the closed form, M and h from the Lagrangian,
// the derivatives and step_rows, on the same varied chains (relative friction, absolute angles).
// Uses only the flat include paths, which every version has (later as forwarding headers).
#include <benchmark/benchmark.h>

#include <ipend/batch.hpp>
#include <ipend/ipend.hpp>
#include <random>
#include <string>
#include <vector>

namespace {

ipend::Description varied_chain(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  ipend::Description d;
  d.cart.mass = 2.0 * u(rng);
  d.cart.damping = 0.3 * u(rng);
  for (int i = 0; i < n; ++i) {
    ipend::LinkSpec l = ipend::rod(0.3 * u(rng), 0.4 * u(rng), 0.02 * u(rng));
    l.com = l.length * 0.5 * u(rng);
    l.inertia = l.mass * l.length * l.length / 12.0 * u(rng);
    d.links.push_back(l);
  }
  return d;
}

enum class Kernel { fd, aba, closed_form, mass_matrix, bias_forces, derivatives, step_rows };

template <Kernel K>
void run(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const ipend::Model<double> model(varied_chain(n));
  ipend::Data<double> data(model);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-1.0, 1.0);
  Eigen::VectorXd q(n + 1), v(n + 1);
  for (int i = 0; i <= n; ++i) {
    q(i) = a(rng);
    v(i) = a(rng);
  }
  const double u = 0.3;
  constexpr std::ptrdiff_t rows = 64;
  ipend::StepData<double> sd(model);
  std::vector<double> z(static_cast<std::size_t>(rows * 2 * (n + 1))), inputs(rows, u);
  for (double& x : z) x = 0.1 * a(rng);
  for (auto _ : state) {
    if constexpr (K == Kernel::fd) benchmark::DoNotOptimize(ipend::forward_dynamics(model, data, q, v, u).data());
    if constexpr (K == Kernel::aba) benchmark::DoNotOptimize(ipend::aba(model, data, q, v, u).data());
    if constexpr (K == Kernel::closed_form)
      benchmark::DoNotOptimize(ipend::closed_form_dynamics(model, data, q, v, u).data());
    if constexpr (K == Kernel::mass_matrix) benchmark::DoNotOptimize(ipend::mass_matrix(model, data, q).data());
    if constexpr (K == Kernel::bias_forces) benchmark::DoNotOptimize(ipend::bias_forces(model, data, q, v).data());
    if constexpr (K == Kernel::derivatives)
      benchmark::DoNotOptimize(ipend::forward_dynamics_derivatives(model, data, q, v, u).data());
    if constexpr (K == Kernel::step_rows) {
      ipend::step_rows(model, sd, z.data(), inputs.data(), 0, rows, 1e-4);
      benchmark::DoNotOptimize(z.data());
    }
    benchmark::ClobberMemory();
  }
}

template <Kernel K>
void add(const char* name, std::vector<int> sizes) {
  benchmark::internal::Benchmark* b = benchmark::RegisterBenchmark(name, run<K>);
  for (int n : sizes) b->Arg(n);
}

const int registered = [] {
  const std::vector<int> all{1, 2, 5, 20, 100};
  add<Kernel::fd>("fd", all);
  add<Kernel::aba>("aba", all);
  add<Kernel::closed_form>("closed_form", {1, 2});
  add<Kernel::mass_matrix>("mass_matrix", all);
  add<Kernel::bias_forces>("bias_forces", all);
  add<Kernel::derivatives>("derivatives", {1, 2, 5, 20});
  add<Kernel::step_rows>("step_rows", {1, 2, 5});
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
