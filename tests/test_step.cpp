// SPDX-License-Identifier: MIT
// One step of the discrete-time model (step.hpp): rk4_step against RK4 written out here from
// forward_dynamics, semi_implicit_euler_step against its two-line definition, and the chain-rule
// Jacobians A = ∂z⁺/∂z, B = ∂z⁺/∂u of rk4_step_derivatives and
// semi_implicit_euler_step_derivatives against central finite differences of the steps in long
// double; run-time and compile-time link counts; argument checks.
#include <algorithm>
#include <ipend/integration/step.hpp>
#include <limits>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

using LD = long double;
using VectorLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;

constexpr int kStepOptions = 4;
const char* const kStepOptionNames[kStepOptions] = {
    "top/cw, absolute angles, force input", "relative angles, bottom frame, ccw", "simplified",
    "acceleration input, right frame, absolute friction"};

Description step_options(int n, int option) {
  Description d = chain(n, static_cast<unsigned>(3000 + 17 * n + option));
  switch (option) {
    case 1:
      d.angles = Angles::relative;
      d.frame = {Reference::bottom, Direction::ccw};
      break;
    case 2:
      d.simplified = true;
      d.frame = {Reference::left, Direction::cw};
      break;
    case 3:
      d.input = Input::acceleration;
      d.frame = {Reference::right, Direction::cw};
      d.friction = Friction::absolute;
      break;
    default:
      break;
  }
  WeightSpec& w = d.links.back().weight;
  w.shape = Shape::sphere;
  w.mass = 0.15;
  w.radius = 0.03;
  return d;
}

/// z = (q, v) far from the equilibria: x in ±1, angles in ±π, rates in ±2.
Eigen::VectorXd step_state(int nv, std::mt19937& rng) {
  // Entry by entry: GCC 12 -O3 misreads segment assignments of small random vectors here as a
  // buffer overflow (-Wstringop-overflow, a false positive inside Eigen's packet copy).
  std::uniform_real_distribution<double> position(-1.0, 1.0), angle(-EIGEN_PI, EIGEN_PI),
      rate(-2.0, 2.0);
  Eigen::VectorXd z(2 * nv);
  for (int i = 0; i < nv; ++i) z(i) = i == 0 ? position(rng) : angle(rng);
  for (int i = 0; i < nv; ++i) z(nv + i) = rate(rng);
  return z;
}

enum class Method { rk4, euler };
const char* method_name(Method m) { return m == Method::rk4 ? "rk4" : "semi-implicit Euler"; }

/// [∂z⁺/∂z ∂z⁺/∂u] of the step by central differences in long double, step 1e-6 relative.
Eigen::MatrixXd step_differences(const Description& d, Method method, const Eigen::VectorXd& z,
                                 double u, double dt) {
  const Model<LD> model(d);
  StepData<LD> sd(model);
  const int nz = 2 * model.nv();
  VectorLD x(nz + 1);
  for (int i = 0; i < nz; ++i) x(i) = LD(z(i));
  x(nz) = LD(u);
  auto step = [&](const VectorLD& y) -> VectorLD {
    const LD h = LD(dt);
    if (method == Method::rk4) return rk4_step(model, sd, y.head(nz), y(nz), h);
    return semi_implicit_euler_step(model, sd, y.head(nz), y(nz), h);
  };
  Eigen::MatrixXd J(nz, nz + 1);
  for (int j = 0; j <= nz; ++j) {
    const LD h = LD(1e-6) * std::max(LD(1), std::abs(x(j)));
    VectorLD xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    const VectorLD col = (step(xp) - step(xm)) / (xp(j) - xm(j));
    for (int i = 0; i < nz; ++i) J(i, j) = static_cast<double>(col(i));
  }
  return J;
}

/// The step's A and B against central differences: A − I (the dynamics' part) and B each to
/// 1e-9 of their scale. Returns the worst error / scale.
template <int N>
double check_step_jacobians(const Description& d, Method method, const Eigen::VectorXd& z, double u,
                            double dt) {
  const Model<double, N> model(d);
  StepData<double, N> sd(model), plain(model);
  const int nz = 2 * model.nv();
  const typename StepData<double, N>::VectorZ zz = z;
  const Eigen::VectorXd next = method == Method::rk4
                                   ? rk4_step_derivatives(model, sd, zz, u, dt)
                                   : semi_implicit_euler_step_derivatives(model, sd, zz, u, dt);
  const Eigen::VectorXd next_plain = method == Method::rk4
                                         ? rk4_step(model, plain, zz, u, dt)
                                         : semi_implicit_euler_step(model, plain, zz, u, dt);
  CHECK((next.array() == next_plain.array()).all());
  const Eigen::MatrixXd J = step_differences(d, method, z, u, dt);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nz, nz);
  const Eigen::MatrixXd A = sd.A, dA = A - I, dA_ref = J.leftCols(nz) - I;
  const Eigen::VectorXd B = sd.B, B_ref = J.col(nz);
  const double sa = max_abs(dA_ref), sb = max_abs(B_ref);
  INFO("scale of A − I " << sa << ", of B " << sb);
  IPEND_CHECK_CLOSE(dA, dA_ref, 1e-9 * sa, 1e-9);
  IPEND_CHECK_CLOSE(B, B_ref, 1e-9 * sb, 1e-9);
  return std::max(worst(dA, dA_ref, sa, 0.0), worst(B, B_ref, sb, 0.0));
}

/// k = (v, q̈(q, v, u)) from forward_dynamics.
Eigen::VectorXd slope(const Model<double>& model, Data<double>& data, const Eigen::VectorXd& z,
                      double u) {
  const int nv = model.nv();
  Eigen::VectorXd k(2 * nv);
  k.head(nv) = z.tail(nv);
  k.tail(nv) = forward_dynamics(model, data, z.head(nv), z.tail(nv), u);
  return k;
}

}  // namespace

TEST_CASE(
    "rk4_step_derivatives and semi_implicit_euler_step_derivatives equal long double central "
    "differences") {
  std::mt19937 rng(301);
  double worst_rk4 = 0, worst_euler = 0;
  for (int n : {1, 2, 3, 7}) {
    for (int option = 0; option < kStepOptions; ++option) {
      const Description d = step_options(n, option);
      for (double dt : {0.01, 0.05}) {
        const Eigen::VectorXd z = step_state(n + 1, rng);
        const double u = random_vector(1, 5.0, rng)(0);
        INFO("n " << n << " " << std::string(kStepOptionNames[option]) << " dt " << dt << " z "
                  << z.transpose() << " u " << u);
        for (Method m : {Method::rk4, Method::euler}) {
          INFO(std::string(method_name(m)) << ", run-time n");
          const double w = check_step_jacobians<Eigen::Dynamic>(d, m, z, u, dt);
          (m == Method::rk4 ? worst_rk4 : worst_euler) =
              std::max(m == Method::rk4 ? worst_rk4 : worst_euler, w);
        }
      }
    }
  }
  MESSAGE("worst |A − A_fd|, |B − B_fd| / scale: rk4 " << worst_rk4 << ", semi-implicit Euler "
                                                       << worst_euler);
}

template <int N>
void step_fixed_vs_dynamic(std::mt19937& rng) {
  for (int option = 0; option < kStepOptions; ++option) {
    const Description d = step_options(N, option);
    const Eigen::VectorXd z = step_state(N + 1, rng);
    const double u = random_vector(1, 5.0, rng)(0), dt = 0.02;
    INFO("compile-time N " << N << " " << std::string(kStepOptionNames[option]));
    for (Method m : {Method::rk4, Method::euler}) {
      INFO(std::string(method_name(m)));
      check_step_jacobians<N>(d, m, z, u, dt);
      const Model<double, N> fixed(d);
      StepData<double, N> fs(fixed);
      const Model<double> dynamic(d);
      StepData<double> ds(dynamic);
      const Eigen::Matrix<double, 2 * N + 2, 1> zf = z;
      if (m == Method::rk4) {
        rk4_step_derivatives(fixed, fs, zf, u, dt);
        rk4_step_derivatives(dynamic, ds, z, u, dt);
      } else {
        semi_implicit_euler_step_derivatives(fixed, fs, zf, u, dt);
        semi_implicit_euler_step_derivatives(dynamic, ds, z, u, dt);
      }
      IPEND_CHECK_CLOSE(Eigen::VectorXd(fs.next), ds.next, 1e-14, 1e-14);
      IPEND_CHECK_CLOSE(Eigen::MatrixXd(fs.A), ds.A, 1e-13, 1e-13);
      IPEND_CHECK_CLOSE(Eigen::VectorXd(fs.B), ds.B, 1e-13 * max_abs(ds.B), 1e-13);
    }
  }
}

TEST_CASE("step Jacobians with compile-time link counts N = 1 2 3 7") {
  std::mt19937 rng(302);
  step_fixed_vs_dynamic<1>(rng);
  step_fixed_vs_dynamic<2>(rng);
  step_fixed_vs_dynamic<3>(rng);
  step_fixed_vs_dynamic<7>(rng);
}

TEST_CASE("rk4_step equals RK4 written out from forward_dynamics") {
  std::mt19937 rng(303);
  int bit_equal = 0, total = 0;
  double worst_seen = 0;
  for (int n : {1, 2, 3, 7}) {
    for (int option = 0; option < kStepOptions; ++option) {
      const Description d = step_options(n, option);
      const Model<double> model(d);
      Data<double> data(model);
      StepData<double> sd(model);
      for (double dt : {0.001, 0.01, 0.1}) {
        const Eigen::VectorXd z = step_state(n + 1, rng);
        const double u = random_vector(1, 5.0, rng)(0);
        INFO("n " << n << " " << std::string(kStepOptionNames[option]) << " dt " << dt);
        const Eigen::VectorXd k1 = slope(model, data, z, u);
        const Eigen::VectorXd k2 = slope(model, data, z + (0.5 * dt) * k1, u);
        const Eigen::VectorXd k3 = slope(model, data, z + (0.5 * dt) * k2, u);
        const Eigen::VectorXd k4 = slope(model, data, z + dt * k3, u);
        const Eigen::VectorXd expected = z + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
        const Eigen::VectorXd next = rk4_step(model, sd, z, u, dt);
        IPEND_CHECK_CLOSE(next, expected, 1e-15 * max_abs(expected), 1e-15);
        worst_seen = std::max(worst_seen, worst(next, expected, max_abs(expected), 0.0));
        bit_equal += (next.array() == expected.array()).all() ? 1 : 0;
        ++total;
      }
    }
  }
  MESSAGE("rk4_step vs hand-written RK4: " << bit_equal << " of " << total << " bit-equal, worst "
                                           << worst_seen);
}

TEST_CASE("semi_implicit_euler_step is v+ = v + dt q̈ then q+ = q + dt v+") {
  std::mt19937 rng(304);
  for (int n : {1, 2, 3, 7}) {
    for (int option = 0; option < kStepOptions; ++option) {
      const Model<double> model(step_options(n, option));
      Data<double> data(model);
      StepData<double> sd(model);
      const int nv = model.nv();
      const Eigen::VectorXd z = step_state(nv, rng);
      const double u = random_vector(1, 5.0, rng)(0), dt = 0.02;
      INFO("n " << n << " " << std::string(kStepOptionNames[option]));
      const Eigen::VectorXd qdd = forward_dynamics(model, data, z.head(nv), z.tail(nv), u);
      Eigen::VectorXd expected(2 * nv);
      expected.tail(nv) = z.tail(nv) + dt * qdd;
      expected.head(nv) = z.head(nv) + dt * expected.tail(nv);
      const Eigen::VectorXd next = semi_implicit_euler_step(model, sd, z, u, dt);
      CHECK((next.array() == expected.array()).all());
      IPEND_CHECK_CLOSE(next, expected, 1e-15, 1e-15);
    }
  }
}

TEST_CASE("steps reject bad arguments naming the field") {
  const Model<double> model(chain(3, 305));
  StepData<double> sd(model);
  const Eigen::VectorXd z = Eigen::VectorXd::Constant(8, 0.1), short_z = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd nan_z = z;
  nan_z(2) = std::nan("");
  const double nan = std::nan("");
  // The four functions check the same arguments the same way.
  auto each = [&](auto&& expect) {
    expect([&](const Eigen::VectorXd& zz, double u, double dt) { rk4_step(model, sd, zz, u, dt); });
    expect([&](const Eigen::VectorXd& zz, double u, double dt) {
      rk4_step_derivatives(model, sd, zz, u, dt);
    });
    expect([&](const Eigen::VectorXd& zz, double u, double dt) {
      semi_implicit_euler_step(model, sd, zz, u, dt);
    });
    expect([&](const Eigen::VectorXd& zz, double u, double dt) {
      semi_implicit_euler_step_derivatives(model, sd, zz, u, dt);
    });
  };
  each([&](auto&& step) {
    CHECK_THROWS_WITH_AS(step(z, 1.0, 0.0), "dt: must be > 0 and finite, got 0", InvalidArgument);
    CHECK_THROWS_WITH_AS(step(z, 1.0, nan), "dt: must be > 0 and finite, got nan", InvalidArgument);
    CHECK_THROWS_WITH_AS(step(z, 1.0, -0.01), "dt: must be > 0 and finite, got -0.01",
                         InvalidArgument);
    CHECK_THROWS_WITH_AS(step(z, 1.0, std::numeric_limits<double>::infinity()),
                         "dt: must be > 0 and finite, got inf", InvalidArgument);
    CHECK_THROWS_WITH_AS(step(short_z, 1.0, 0.01), "z: expected 8 entries, got 7", InvalidArgument);
    CHECK_THROWS_WITH_AS(step(nan_z, 1.0, 0.01), "z[2]: must be finite, got nan", InvalidArgument);
    CHECK_THROWS_WITH_AS(step(z, nan, 0.01), "u: must be finite, got nan", InvalidArgument);
    CHECK_NOTHROW(step(z, 1.0, 0.01));
  });
  const Model<double, 3> fixed(chain(3, 305));
  StepData<double, 3> fs(fixed);
  CHECK_THROWS_WITH_AS(rk4_step(fixed, fs, Eigen::VectorXd(short_z), 1.0, 0.01),
                       "z: expected 8 entries, got 7", InvalidArgument);
  CHECK_THROWS_WITH_AS(
      semi_implicit_euler_step_derivatives(fixed, fs, Eigen::Matrix<double, 8, 1>(z), 1.0, 0.0),
      "dt: must be > 0 and finite, got 0", InvalidArgument);
}
