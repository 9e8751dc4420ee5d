// SPDX-License-Identifier: MIT
// ipend's benchmark suite (Google Benchmark); bench/run.sh runs it and writes the report.
//
// Per n ∈ {1, 2, 3, 5, 10, 20, 50, 100, 200, 500, 1000}, double and float, run-time n (and
// compile-time n ≤ 5): M(q) by CRBA and from the Lagrangian, h(q, v) by RNEA and from the
// Lagrangian, inverse dynamics, forward dynamics by
// CRBA + Cholesky, by ABA and by the default dispatch, and the linearization A, B when
// ipend/control/linearize.hpp exists. Whole jobs: the paper's experiments through ipend/integration/simulate.hpp and
// one RHS evaluation. With MuJoCo: the same model as MJCF, checked once against ipend, then
// mj_forward, the dynamics stages alone and the mass matrix, n ≤ 50.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <ipend/ipend.hpp>
#include <ipend/integration/simulate.hpp>
#include <ipend/integration/step.hpp>
#include <random>
#include <string>
#include <vector>
#if __has_include(<ipend/control/linearize.hpp>)
#include <ipend/control/linearize.hpp>
#define IPEND_BENCH_LINEARIZE 1
#endif
#ifdef IPEND_HAVE_MUJOCO
#include "mujoco_peer.hpp"
#endif

namespace {

using namespace ipend;

const std::vector<int> kSizes = {1, 2, 3, 5, 10, 20, 50, 100, 200, 500, 1000};
/// MuJoCo's XML parser refuses nesting deeper than 100 levels (more than 95 links).
constexpr int kMujocoMaxLinks = 50;

/// A varied n-link chain (non-uniform masses, lengths, CoGs, inertias, damping; the same
/// generator as tests/support.hpp's chain()).
Description chain(int n, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  Description d;
  d.cart.mass = 2.0 * u(rng);
  d.cart.damping = 0.3 * u(rng);
  for (int i = 0; i < n; ++i) {
    LinkSpec l;
    l.mass = 0.3 * u(rng);
    l.length = 0.4 * u(rng);
    l.damping = 0.02 * u(rng);
    l.com = l.length * 0.5 * u(rng);
    l.inertia = l.mass * l.length * l.length / 12.0 * u(rng);
    d.links.push_back(l);
  }
  return d;
}

Eigen::VectorXd random_vector(int size, double a, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-a, a);
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) v(i) = u(rng);
  return v;
}

/// Model, workspace and a random state, all built outside the timed loop.
template <typename Scalar, int N>
struct Fixture {
  using V = typename Data<Scalar, N>::VectorV;
  Model<Scalar, N> model;
  Data<Scalar, N> data;
  V q, v, qdd;
  explicit Fixture(int n)
      : model(chain(n)), data(model), q(model.nv()), v(model.nv()), qdd(model.nv()) {
    std::mt19937 rng(42);
    const Eigen::VectorXd a = random_vector(n + 1, 3.0, rng), b = random_vector(n + 1, 2.0, rng),
                          c = random_vector(n + 1, 1.0, rng);
    for (int i = 0; i <= n; ++i) {
      q(i) = Scalar(a(i));
      v(i) = Scalar(b(i));
      qdd(i) = Scalar(c(i));
    }
  }
};

enum class Quantity {
  crba,
  mass_matrix,
  bias,
  bias_lagrangian,
  rnea,
  fd_crba,
  fd_aba,
  fd,
  linearize
};

const char* name_of(Quantity k) {
  switch (k) {
    case Quantity::crba:
      return "M_crba";
    case Quantity::mass_matrix:
      return "M_lagrangian";
    case Quantity::bias:
      return "h_rnea";
    case Quantity::bias_lagrangian:
      return "h_lagrangian";
    case Quantity::rnea:
      return "inverse_dynamics";
    case Quantity::fd_crba:
      return "fd_crba_cholesky";
    case Quantity::fd_aba:
      return "fd_aba";
    case Quantity::fd:
      return "fd_default";
    case Quantity::linearize:
      return "linearize_AB";
  }
  return "?";
}

template <typename Scalar, int N>
void run(benchmark::State& state, Quantity k) {
  const int n = N == Eigen::Dynamic ? static_cast<int>(state.range(0)) : N;
  Fixture<Scalar, N> f(n);
  const Scalar u(0.3);
  for (auto _ : state) {
    switch (k) {
      case Quantity::crba:
        benchmark::DoNotOptimize(crba(f.model, f.data, f.q).data());
        break;
      case Quantity::mass_matrix:
        benchmark::DoNotOptimize(mass_matrix(f.model, f.data, f.q).data());
        break;
      case Quantity::bias:
        benchmark::DoNotOptimize(bias_forces_rnea(f.model, f.data, f.q, f.v).data());
        break;
      case Quantity::bias_lagrangian:
        benchmark::DoNotOptimize(bias_forces(f.model, f.data, f.q, f.v).data());
        break;
      case Quantity::rnea:
        benchmark::DoNotOptimize(rnea(f.model, f.data, f.q, f.v, f.qdd).data());
        break;
      case Quantity::fd_crba:
        benchmark::DoNotOptimize(forward_dynamics_crba(f.model, f.data, f.q, f.v, u).data());
        break;
      case Quantity::fd_aba:
        benchmark::DoNotOptimize(aba(f.model, f.data, f.q, f.v, u).data());
        break;
      case Quantity::fd:
        benchmark::DoNotOptimize(forward_dynamics(f.model, f.data, f.q, f.v, u).data());
        break;
      case Quantity::linearize:
        break;
    }
    benchmark::ClobberMemory();
  }
  state.SetComplexityN(n);
}

#ifdef IPEND_BENCH_LINEARIZE
void run_linearize(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Model<double> model(chain(n));
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(n + 1);
  for (auto _ : state) {
    const Linearization<double> lin = linearize(model, q);
    benchmark::DoNotOptimize(lin.A.data());
    benchmark::DoNotOptimize(lin.B.data());
    benchmark::ClobberMemory();
  }
  state.SetComplexityN(n);
}
#endif

benchmark::BigO fit_of(Quantity k) {
  switch (k) {
    case Quantity::crba:
    case Quantity::mass_matrix:
      return benchmark::oNSquared;
    case Quantity::fd_crba:
      return benchmark::oNCubed;
    case Quantity::linearize:
      return benchmark::oAuto;
    default:
      return benchmark::oN;
  }
}

template <typename Scalar>
const char* scalar_name() {
  return std::is_same_v<Scalar, float> ? "float" : "double";
}

template <typename Scalar>
void register_dynamic(Quantity k, int max_n) {
  benchmark::internal::Benchmark* b = benchmark::RegisterBenchmark(
      (std::string(name_of(k)) + "<" + scalar_name<Scalar>() + ">").c_str(),
      [k](benchmark::State& s) { run<Scalar, Eigen::Dynamic>(s, k); });
  for (int n : kSizes)
    if (n <= max_n) b->Arg(n);
  b->Complexity(fit_of(k));
}

template <typename Scalar, int N>
void register_fixed(Quantity k) {
  benchmark::RegisterBenchmark(
      (std::string(name_of(k)) + "<" + scalar_name<Scalar>() + ",N=" + std::to_string(N) + ">")
          .c_str(),
      [k](benchmark::State& s) { run<Scalar, N>(s, k); })
      ->Arg(N);
}

template <typename Scalar>
void register_all() {
  for (Quantity k :
       {Quantity::crba, Quantity::mass_matrix, Quantity::bias, Quantity::bias_lagrangian,
        Quantity::rnea, Quantity::fd_crba, Quantity::fd_aba, Quantity::fd}) {
    register_dynamic<Scalar>(k, 1000);
    register_fixed<Scalar, 1>(k);
    register_fixed<Scalar, 2>(k);
    register_fixed<Scalar, 3>(k);
    register_fixed<Scalar, 5>(k);
  }
}

// ---- derivatives, M and h (docs/DERIVATIVES.md) ---------------------------------------------
// d/<what>/<angles>/<n>: every quantity next to forward_dynamics in the same run, for absolute
// and relative angles (the peers' joints are relative), so that report.py can give ratios.

const std::vector<int> kDerivativeSizes = {1, 2, 5, 10, 20, 50, 100};

template <typename Body>
void register_derivative(const std::string& what, Angles angles, int max_n, Body body) {
  benchmark::internal::Benchmark* b = benchmark::RegisterBenchmark(
      ("d/" + what + "/" + to_string(angles)).c_str(), [angles, body](benchmark::State& state) {
        const int n = static_cast<int>(state.range(0));
        Description d = chain(n);
        d.angles = angles;
        const Model<double> model(d);
        Data<double> data(model);
        StepData<double> step(model);
        std::mt19937 rng(42);
        const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng),
                              v = random_vector(n + 1, 2.0, rng),
                              a = random_vector(n + 1, 1.0, rng);
        Eigen::VectorXd z(2 * n + 2);
        z << q, v;
        for (auto _ : state) {
          body(model, data, step, q, v, a, z);
          benchmark::ClobberMemory();
        }
      });
  for (int n : kDerivativeSizes)
    if (n <= max_n) b->Arg(n);
}

void register_derivatives() {
  using M = Model<double>;
  using D = Data<double>;
  using S = StepData<double>;
  using V = Eigen::VectorXd;
  for (Angles angles : {Angles::absolute, Angles::relative}) {
    register_derivative("fd", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V& v, const V&, const V&) {
                          benchmark::DoNotOptimize(forward_dynamics(m, d, q, v, 0.3).data());
                        });
    register_derivative("fd_derivatives", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V& v, const V&, const V&) {
                          forward_dynamics_derivatives(m, d, q, v, 0.3);
                          benchmark::DoNotOptimize(d.dqdd_dq.data());
                        });
    register_derivative("rnea_derivatives", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V& v, const V& a, const V&) {
                          rnea_derivatives(m, d, q, v, a);
                          benchmark::DoNotOptimize(d.dtau_dq.data());
                        });
    register_derivative("M_lagrangian", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V&, const V&, const V&) {
                          benchmark::DoNotOptimize(mass_matrix(m, d, q).data());
                        });
    register_derivative("M_crba", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V&, const V&, const V&) {
                          benchmark::DoNotOptimize(crba(m, d, q).data());
                        });
    register_derivative("h_lagrangian", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V& v, const V&, const V&) {
                          benchmark::DoNotOptimize(bias_forces(m, d, q, v).data());
                        });
    register_derivative("h_rnea", angles, 100,
                        [](const M& m, D& d, S&, const V& q, const V& v, const V&, const V&) {
                          benchmark::DoNotOptimize(bias_forces_rnea(m, d, q, v).data());
                        });
    register_derivative("rk4_step_derivatives", angles, 10,
                        [](const M& m, D&, S& s, const V&, const V&, const V&, const V& z) {
                          benchmark::DoNotOptimize(rk4_step_derivatives(m, s, z, 0.3, 1e-3).data());
                          benchmark::DoNotOptimize(s.A.data());
                        });
#ifdef IPEND_BENCH_LINEARIZE
    register_derivative("linearize", angles, 100,
                        [](const M& m, D&, S&, const V& q, const V& v, const V&, const V&) {
                          const Linearization<double> lin = linearize(m, q, v, 0.3);
                          benchmark::DoNotOptimize(lin.A.data());
                        });
#endif
  }
}

// ---- whole jobs -------------------------------------------------------------------------------

LinkSpec rod(double m, double L, double damping) {
  LinkSpec l;
  l.mass = m;
  l.length = L;
  l.damping = damping;
  return l;
}

/// docs/MODEL.md §9: single and double, with an optional weight on link 2 of double.
Description single_pendulum() {
  Description d;
  d.cart.mass = 0.5;
  d.cart.damping = 0.5;
  d.links = {rod(0.2, 0.5, 0.005)};
  return d;
}
Description double_pendulum(Shape shape = Shape::none) {
  Description d;
  d.cart.mass = 1.5;
  d.cart.damping = 0.5;
  d.links = {rod(0.5, 0.5, 0.05), rod(0.75, 0.75, 0.05)};
  WeightSpec& w = d.links[1].weight;
  w.shape = shape;
  w.mass = shape == Shape::none ? 0.0 : 0.25;
  w.radius = shape == Shape::ring ? 0.0 : 0.05;
  w.height = 0.1;
  w.inner_radius = 0.04;
  w.outer_radius = 0.06;
  return d;
}

/// The upright equilibrium at rest in the model's frame.
Eigen::VectorXd upright(const Description& d) {
  const int nv = static_cast<int>(d.links.size()) + 1;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * nv);
  const double s = d.frame.direction == Direction::cw ? 1.0 : -1.0;
  const double quarter = d.frame.reference == Reference::right    ? 1.0
                         : d.frame.reference == Reference::bottom ? 2.0
                         : d.frame.reference == Reference::left   ? -1.0
                                                                  : 0.0;
  z(1) = -s * quarter * EIGEN_PI / 2;  // φ_1 = φ_ref + s θ_1 = 0
  return z;
}

struct Job {
  std::vector<Description> models;  ///< every run of the figure
  double horizon;
  Stepper stepper;
  double rtol;
};

/// Runs every model of the job through simulate; N is the compile-time link count (or Dynamic).
template <int N = Eigen::Dynamic>
void run_job(benchmark::State& state, const Job& job) {
  SimulationOptions o;
  o.t_end = job.horizon;
  o.dt = 0.01;
  o.stepper = job.stepper;
  o.rtol = job.rtol;
  o.atol = job.rtol * 1e-2;
  o.step = 1e-3;
  const InputSignal push = InputSignal::pulse(0.2, 0.0, 0.1);
  std::vector<Model<double, N>> models;
  std::vector<Eigen::VectorXd> z0;
  for (const Description& d : job.models) {
    models.emplace_back(d);
    z0.push_back(upright(d));
  }
  std::size_t evaluations = 0;
  for (auto _ : state) {
    evaluations = 0;
    for (std::size_t i = 0; i < models.size(); ++i) {
      const SimulationResult r = simulate(models[i], z0[i], push, o, nullptr);
      evaluations += r.evaluations;
      benchmark::DoNotOptimize(r.z_final.data());
    }
  }
  const double simulated = job.horizon * static_cast<double>(models.size());
  state.counters["rhs_evals"] = static_cast<double>(evaluations);
  state.counters["sim_s_per_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsIterationInvariantRate);
}

void register_jobs() {
  Description fig5b = single_pendulum();
  fig5b.simplified = true;
  std::vector<Description> fig7, fig8;
  for (Reference r : {Reference::top, Reference::left, Reference::bottom, Reference::right}) {
    Description d = single_pendulum();
    d.frame.reference = r;
    fig7.push_back(d);
  }
  for (Direction dir : {Direction::cw, Direction::ccw}) {
    Description d = double_pendulum();
    d.frame.direction = dir;
    fig8.push_back(d);
  }
  const std::vector<Description> fig6 = {double_pendulum(), double_pendulum(Shape::sphere),
                                         double_pendulum(Shape::cylinder),
                                         double_pendulum(Shape::ring)};
  struct Named {
    const char* name;
    std::vector<Description> models;
    double horizon;
  };
  const std::vector<Named> figures = {
      {"fig5_single_complete_simplified", {single_pendulum(), fig5b}, 20.0},
      {"fig6_double_4_weights", fig6, 30.0},
      {"fig7_single_4_references", fig7, 20.0},
      {"fig8_double_cw_ccw", fig8, 30.0}};
  for (const Named& f : figures)
    for (double rtol : {1e-8, 1e-12})
      benchmark::RegisterBenchmark(
          (std::string("job/") + f.name + "/dopri5_rtol" + (rtol == 1e-8 ? "1e-8" : "1e-12"))
              .c_str(),
          [job = Job{f.models, f.horizon, Stepper::dopri5, rtol}](benchmark::State& s) {
            run_job(s, job);
          })
          ->Unit(benchmark::kMicrosecond);
  for (const Named& f : figures)
    benchmark::RegisterBenchmark((std::string("job/") + f.name + "/rk4_1ms").c_str(),
                                 [job = Job{f.models, f.horizon, Stepper::rk4, 0.0}](
                                     benchmark::State& s) { run_job(s, job); })
        ->Unit(benchmark::kMicrosecond);
  // The two headline jobs of the speed targets: the 30 s figure-6 run with a weight, and 10 s of
  // double by RK4.
  benchmark::RegisterBenchmark(
      "job/fig6_double_sphere_30s/dopri5_rtol1e-8",
      [job = Job{{double_pendulum(Shape::sphere)}, 30.0, Stepper::dopri5, 1e-8}](
          benchmark::State& s) { run_job(s, job); })
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("job/double_10s/rk4_1ms", [job = Job{{double_pendulum()},
                                                                    10.0,
                                                                    Stepper::rk4,
                                                                    0.0}](benchmark::State& s) {
    run_job(s, job);
  })->Unit(benchmark::kMicrosecond);
  // The same two with the link count fixed at compile time (Model<double, 2>: std::array state).
  benchmark::RegisterBenchmark(
      "job/fig6_double_sphere_30s_N2/dopri5_rtol1e-8",
      [job = Job{{double_pendulum(Shape::sphere)}, 30.0, Stepper::dopri5, 1e-8}](
          benchmark::State& s) { run_job<2>(s, job); })
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("job/double_10s_N2/rk4_1ms", [job = Job{{double_pendulum()},
                                                                       10.0,
                                                                       Stepper::rk4,
                                                                       0.0}](benchmark::State& s) {
    run_job<2>(s, job);
  })->Unit(benchmark::kMicrosecond);
  // One evaluation of the simulation's right-hand side ż = (v, q̈).
  benchmark::RegisterBenchmark("job/rhs_one_evaluation",
                               [](benchmark::State& state) {
                                 const int n = static_cast<int>(state.range(0));
                                 const Model<double> model(chain(n));
                                 const InputSignal push = InputSignal::pulse(0.2, 0.0, 0.1);
                                 OdeSystem<> rhs(model, push);
                                 std::mt19937 rng(3);
                                 const Eigen::VectorXd z = random_vector(2 * n + 2, 1.0, rng);
                                 std::vector<double> zz(z.data(), z.data() + z.size()),
                                     dz(zz.size());
                                 for (auto _ : state) {
                                   rhs(zz, dz, 0.05);
                                   benchmark::DoNotOptimize(dz.data());
                                   benchmark::ClobberMemory();
                                 }
                               })
      ->Arg(1)
      ->Arg(2)
      ->Arg(10)
      ->Arg(100);
}

// ---- MuJoCo -----------------------------------------------------------------------------------

#ifdef IPEND_HAVE_MUJOCO
enum class MjPath { forward, dynamics, mass_matrix, full_m };

const char* name_of(MjPath p) {
  switch (p) {
    case MjPath::forward:
      return "mujoco_mj_forward";
    case MjPath::dynamics:
      return "mujoco_fd_stages";
    case MjPath::mass_matrix:
      return "mujoco_M_crb_fullM";
    case MjPath::full_m:
      return "mujoco_mj_fullM";
  }
  return "?";
}

void run_mujoco(benchmark::State& state, MjPath p) {
  const int n = static_cast<int>(state.range(0));
  const Description d = chain(n);
  std::mt19937 rng(42);
  const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
  peer::Mujoco mj(d);
  mj.set_state(q, v, 0.3);
  mj.forward();
  for (auto _ : state) {
    switch (p) {
      case MjPath::forward:
        mj.forward();
        break;
      case MjPath::dynamics:
        mj.dynamics();
        break;
      case MjPath::mass_matrix:
        benchmark::DoNotOptimize(mj.mass_matrix().data());
        break;
      case MjPath::full_m:
        benchmark::DoNotOptimize(mj.full_m().data());
        break;
    }
    benchmark::DoNotOptimize(mj.data()->qacc);
    benchmark::ClobberMemory();
  }
  state.SetComplexityN(n);
}

/// Checks once per n that MuJoCo and ipend agree (M, h, q̈) to 1e-10 relative; false if not.
bool check_mujoco() {
  bool ok = true;
  for (int n : kSizes) {
    if (n > kMujocoMaxLinks) break;
    std::mt19937 rng(42);
    const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
    const double err = peer::agreement(chain(n), q, v, 0.3);
    std::fprintf(stderr, "MuJoCo agreement n = %d: worst relative difference %.3g\n", n, err);
    ok = ok && err <= 1e-10;
  }
  return ok;
}

void register_mujoco() {
  for (MjPath p : {MjPath::forward, MjPath::dynamics, MjPath::mass_matrix, MjPath::full_m}) {
    benchmark::internal::Benchmark* b =
        benchmark::RegisterBenchmark(name_of(p), [p](benchmark::State& s) { run_mujoco(s, p); });
    for (int n : kSizes)
      if (n <= kMujocoMaxLinks) b->Arg(n);
    b->Complexity(p == MjPath::mass_matrix || p == MjPath::full_m ? benchmark::oNSquared
                                                                  : benchmark::oN);
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
  register_all<double>();
  register_all<float>();
#ifdef IPEND_BENCH_LINEARIZE
  benchmark::internal::Benchmark* lin =
      benchmark::RegisterBenchmark("linearize_AB<double>", run_linearize);
  for (int n : kSizes)
    if (n <= 200) lin->Arg(n);
  lin->Complexity(benchmark::oAuto);
#endif
  register_derivatives();
  register_jobs();
#ifdef IPEND_HAVE_MUJOCO
  if (!check_mujoco()) {
    std::fprintf(stderr, "MuJoCo disagrees with ipend beyond 1e-10: not benchmarking it\n");
    return 1;
  }
  register_mujoco();
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
