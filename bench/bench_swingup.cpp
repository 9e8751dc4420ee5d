// SPDX-License-Identifier: MIT
// Swing-up benchmark (docs/SWINGUP.md): solve time, iterations and final cost of the three
// examples, the optimizer from u = 0 on the analytic RK4-step Jacobians (run-time and
// compile-time link count) against the same optimizer on automatic-differentiation Jacobians,
// the default swing-up (plan_trajectory's multi-start and the plan) on one thread and on every
// core (wall time), and the model's own forward dynamics as the baseline of the same run.
// bench/run.sh runs it and prints the ratios.
#include <benchmark/benchmark.h>

#include <ipend/io/json.hpp>
#include <ipend/control/trajectory_optimization.hpp>
#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "../examples/swingup_examples.hpp"

namespace {

using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;

/// Φ(z, u; dt) as Rk4Discretization, its Jacobians by forward-mode autodiff through rk4_step
/// (2n + 3 directional derivatives carried along every operation).
class AutodiffRk4 {
 public:
  static constexpr int NZ = Eigen::Dynamic;
  using VectorZ = Eigen::VectorXd;
  using MatrixZ = Eigen::MatrixXd;

  AutodiffRk4(const ipend::Description& d, double dt)
      : model_(d), ad_model_(d), step_(model_), ad_step_(ad_model_), dt_(dt) {}
  int state_size() const { return 2 * model_.nv(); }
  double dt() const { return dt_; }
  template <typename DZ>
  void step(const Eigen::MatrixBase<DZ>& z, double u, VectorZ& next) {
    next = ipend::rk4_step(model_, step_, z, u, dt_);
  }
  template <typename DZ>
  void step_derivatives(const Eigen::MatrixBase<DZ>& z, double u, VectorZ& next, MatrixZ& A,
                        VectorZ& B) {
    const int nz = state_size();
    Eigen::Matrix<AD, Eigen::Dynamic, 1> za(nz);
    for (int i = 0; i < nz; ++i) za(i) = AD(z(i), nz + 1, i);
    const AD ua(u, nz + 1, nz);
    const AD dta(dt_, Eigen::VectorXd::Zero(nz + 1));
    const Eigen::Matrix<AD, Eigen::Dynamic, 1>& out =
        ipend::rk4_step(ad_model_, ad_step_, za, ua, dta);
    for (int i = 0; i < nz; ++i) {
      next(i) = out(i).value();
      A.row(i) = out(i).derivatives().head(nz).transpose();
      B(i) = out(i).derivatives()(nz);
    }
  }

 private:
  ipend::Model<double> model_;
  ipend::Model<AD> ad_model_;
  ipend::StepData<double> step_;
  ipend::StepData<AD> ad_step_;
  double dt_;
};

ipend::Description load(const ipend::examples::SwingupExample& ex) {
  return ipend::load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + ex.model);
}

void report(benchmark::State& state, const ipend::TrajectoryResult& r) {
  if (!r.converged) state.SkipWithError("no swing-up found");
  state.counters["iterations"] = r.iterations;
  state.counters["cost"] = r.cost;
  state.counters["final_error"] = r.final_state_error;
}

template <int N>
void solve(benchmark::State& state, const ipend::examples::SwingupExample& ex) {
  const ipend::Model<double, N> model(load(ex));
  const ipend::TrajectoryProblem p = ipend::examples::swingup_problem(model, ex);
  ipend::TrajectoryResult r;
  for (auto _ : state) {
    ipend::Rk4Discretization<N> step(model, p.dt);
    r = ipend::optimize_trajectory(step, model.links(), p);
    benchmark::DoNotOptimize(r.u.data());
  }
  report(state, r);
}

void solve_autodiff(benchmark::State& state, const ipend::examples::SwingupExample& ex) {
  const ipend::Description d = load(ex);
  const ipend::Model<double> model(d);
  const ipend::TrajectoryProblem p = ipend::examples::swingup_problem(model, ex);
  ipend::TrajectoryResult r;
  for (auto _ : state) {
    AutodiffRk4 step(d, p.dt);
    r = ipend::optimize_trajectory(step, model.links(), p);
    benchmark::DoNotOptimize(r.u.data());
  }
  report(state, r);
}

/// The default swing-up (plan_trajectory: the multi-start, then the plan's gains) on `threads`
/// threads (0: every core), wall time; the counters give the winning start's J and the starts.
void plan_default(benchmark::State& state, const ipend::examples::SwingupExample& ex, int threads) {
  const ipend::Model<double> model(load(ex));
  const ipend::TrajectoryProblem p = ipend::examples::swingup_problem(model, ex);
  ipend::TrajectoryOptions o;
  o.threads = threads;
  ipend::Plan plan;
  for (auto _ : state) {
    plan = ipend::plan_trajectory(model, p, o, 5.0);
    benchmark::DoNotOptimize(plan.u.data());
  }
  report(state, plan.optimization);
  int converged = 0;
  for (const ipend::StartReport& s : plan.starts) converged += s.converged;
  state.counters["starts"] = static_cast<double>(plan.starts.size());
  state.counters["converged_starts"] = converged;
}

void forward_dynamics(benchmark::State& state, const ipend::examples::SwingupExample& ex) {
  const ipend::Model<double> model(load(ex));
  ipend::Data<double> data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(model.nv(), 0.3), v = q;
  for (auto _ : state) {
    q(1) += 1e-9;
    benchmark::DoNotOptimize(ipend::forward_dynamics(model, data, q, v, 0.5).data());
  }
}

const int registered = [] {
  for (const ipend::examples::SwingupExample& ex : ipend::examples::swingup_examples()) {
    const std::string name = ex.name;
    benchmark::RegisterBenchmark(("swingup/" + name + "/analytic").c_str(),
                                 [&ex](benchmark::State& s) { solve<Eigen::Dynamic>(s, ex); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("swingup/" + name + "/analytic_fixed_n").c_str(),
                                 [&ex](benchmark::State& s) {
                                   if (std::string(ex.name) == "single") solve<1>(s, ex);
                                   if (std::string(ex.name) == "double") solve<2>(s, ex);
                                   if (std::string(ex.name) == "triple") solve<3>(s, ex);
                                 })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("swingup/" + name + "/autodiff").c_str(),
                                 [&ex](benchmark::State& s) { solve_autodiff(s, ex); })
        ->Unit(benchmark::kMillisecond);
    for (int threads : {1, 0})
      benchmark::RegisterBenchmark(
          ("swingup/" + name + "/multi_start_" + (threads == 1 ? "1_thread" : "all_cores")).c_str(),
          [&ex, threads](benchmark::State& s) { plan_default(s, ex, threads); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    benchmark::RegisterBenchmark(("swingup/" + name + "/forward_dynamics").c_str(),
                                 [&ex](benchmark::State& s) { forward_dynamics(s, ex); });
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
