// SPDX-License-Identifier: MIT
// lqe() and dlqe() (ipend/control/kalman.hpp): the double integrator's and the scalar system's
// gains by hand, the Riccati equations recomputed here, and Octave's control package (lqe,
// dlqe) on pendulum linearizations of every option; an undetectable pair and bad input name the
// argument.
#include <ipend/control/equilibria.hpp>
#include <ipend/control/kalman.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/io/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "octave_control.hpp"
#include "support.hpp"

namespace {

using namespace ipend;

/// A pendulum of option combination k with random parameters (1–3 links).
Description kalman_model(int k, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.3, 1.5);
  Description d;
  const Reference refs[] = {Reference::top, Reference::right, Reference::bottom, Reference::left};
  d.frame.reference = refs[k % 4];
  d.frame.direction = (k / 2) % 2 ? Direction::ccw : Direction::cw;
  d.angles = (k / 4) % 2 ? Angles::relative : Angles::absolute;
  d.friction = (k / 3) % 2 ? Friction::absolute : Friction::relative;
  d.input = k % 5 == 2 ? Input::acceleration : Input::force;
  d.cart.mass = U(rng);
  d.cart.damping = 0.3 * U(rng);
  for (int i = 0; i < 1 + k % 3; ++i) d.links.push_back(rod(0.4 * U(rng), 0.6 * U(rng), 0.02 * U(rng)));
  return d;
}

}  // namespace

TEST_CASE("lqe: the double integrator measured in position - L1 = sqrt(2) (q/r)^(1/4) and L2 = (q/r)^(1/2)") {
  // ẍ = w (variance q), y = x + v (variance r): the filter's characteristic polynomial is
  // s² + L₁ s + L₂ with L₂ = √(q/r) and L₁ = √(2 L₂) (the CARE solved by hand).
  Eigen::MatrixXd A(2, 2), C(1, 2), Q = Eigen::MatrixXd::Zero(2, 2), R(1, 1);
  A << 0, 1, 0, 0;
  C << 1, 0;
  for (const double q : {1.0, 0.01, 1e4}) {
    for (const double r : {1.0, 1e-6}) {
      Q(1, 1) = q;
      R(0, 0) = r;
      const Kalman<double> k = lqe(A, C, Q, R);
      CAPTURE(q);
      CAPTURE(r);
      CHECK(test::close(k.gain(1, 0), std::sqrt(q / r), 0.0, 1e-10));
      CHECK(test::close(k.gain(0, 0), std::sqrt(2.0 * std::sqrt(q / r)), 0.0, 1e-10));
      CHECK(k.residual < 1e-12);
    }
  }
}

TEST_CASE("dlqe: the scalar system x' = a x + w - y = x + v by the quadratic formula") {
  // P = a² P r / (P + r) + q  ⇔  P² + (r − a² r − q) P − q r = 0; M = P / (P + r); Z = M r.
  for (const double a : {0.5, 1.0, 1.3}) {
    for (const double q : {0.1, 2.0}) {
      const double r = 0.7, b = r - a * a * r - q;
      const double P = 0.5 * (-b + std::sqrt(b * b + 4 * q * r));
      const Kalman<double> k = dlqe(MatrixX<double>(MatrixX<double>::Constant(1, 1, a)),
                                    MatrixX<double>::Constant(1, 1, 1.0),
                                    MatrixX<double>::Constant(1, 1, q), MatrixX<double>::Constant(1, 1, r));
      CAPTURE(a);
      CAPTURE(q);
      CHECK(test::close(k.P(0, 0), P, 0.0, 1e-12));
      CHECK(test::close(k.gain(0, 0), P / (P + r), 0.0, 1e-12));
      CHECK(test::close(k.Z(0, 0), P * r / (P + r), 0.0, 1e-12));
      CHECK(test::close(k.estimator_eigenvalues(0).real(), a * (1 - P / (P + r)), 1e-14, 1e-12));
    }
  }
}

TEST_CASE("lqe and dlqe: the gains and covariances of Octave's control package to 1e-8 on pendulums") {
  if (!test::have_octave_control()) {
    test::skip_test("no octave-cli with the control package (Debian octave-control)");
    return;
  }
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> U(0.5, 2.0);
  std::ostringstream script;
  script << "pkg load control;\n";
  struct Design {
    Eigen::MatrixXd gain, P;
    double residual;
  };
  std::vector<Design> ours;
  for (int k = 0; k < 16; ++k) {
    const Model<double> model(kalman_model(k, rng));
    const int nz = 2 * model.nv();
    std::vector<bool> up(static_cast<std::size_t>(model.links()), k % 2 == 0);
    Linearization<double> lin = linearize(model, equilibrium(model, up).q);
    // Measured: the positions (x and every angle), and every third design a rate too.
    std::vector<int> measured;
    for (int i = 0; i < model.nv(); ++i) measured.push_back(i);
    if (k % 3 == 0) measured.push_back(model.nv() + 1);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(measured.size()), nz);
    for (std::size_t i = 0; i < measured.size(); ++i) C(static_cast<Eigen::Index>(i), measured[i]) = 1.0;
    Eigen::VectorXd q(nz), r(C.rows());
    for (int i = 0; i < nz; ++i) q(i) = (i < model.nv() ? 1e-6 : 1e-2) * U(rng);
    for (Eigen::Index i = 0; i < r.size(); ++i) r(i) = 1e-6 * U(rng);
    const Eigen::MatrixXd Q = q.asDiagonal(), R = r.asDiagonal();
    const bool discrete = k % 4 == 3;
    if (discrete) lin.A = c2d(lin, 0.01).A;
    const Kalman<double> est = discrete ? dlqe(lin.A, C, Q, R) : lqe(lin.A, C, Q, R);
    ours.push_back({est.gain, est.P, est.residual});
    script << "A = " << test::octave_matrix(lin.A) << "; C = " << test::octave_matrix(C) << "; Q = "
           << test::octave_matrix(Q) << "; R = " << test::octave_matrix(R) << ";\n"
           << (discrete ? "[L, P] = dlqe(A, eye(" : "[L, P] = lqe(A, eye(") << nz
           << "), C, Q, R);\nprintf('%.17g\\n', L, P);\n";
  }
  const std::string dir = test::temp_path("kalman_octave");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/run.m") << script.str();
  REQUIRE(test::shell_status("cd '" + dir + "' && octave-cli --no-window-system --quiet run.m > out.txt 2>/dev/null") == 0);
  std::ifstream in(dir + "/out.txt");
  double worst_gain = 0.0, worst_p = 0.0, worst_residual = 0.0;
  for (const Design& d : ours) {
    Eigen::MatrixXd L(d.gain.rows(), d.gain.cols()), P(d.P.rows(), d.P.cols());
    for (Eigen::Index j = 0; j < L.cols(); ++j)  // Octave prints column by column
      for (Eigen::Index i = 0; i < L.rows(); ++i) REQUIRE(static_cast<bool>(in >> L(i, j)));
    for (Eigen::Index j = 0; j < P.cols(); ++j)
      for (Eigen::Index i = 0; i < P.rows(); ++i) REQUIRE(static_cast<bool>(in >> P(i, j)));
    worst_gain = std::max(worst_gain, (d.gain - L).norm() / L.norm());
    worst_p = std::max(worst_p, (d.P - P).norm() / P.norm());
    worst_residual = std::max(worst_residual, d.residual);
  }
  std::filesystem::remove_all(dir);
  MESSAGE("lqe/dlqe vs Octave: " << ours.size() << " designs, worst relative difference of the gain "
                                 << worst_gain << ", of P " << worst_p << "; worst Riccati residual "
                                 << worst_residual);
  CHECK(worst_gain < 1e-8);
  CHECK(worst_p < 1e-8);
  CHECK(worst_residual < 1e-12);
}

TEST_CASE("lqe: precise encoders on the upright single pendulum - R 10^6 times below Q") {
  // Cᵀ R⁻¹ C of 10⁸ against Q of 10⁻²: the Hamiltonian is balanced before its Schur form (lqr.hpp),
  // else its norm (G's) puts the filter's eigenvalues within the imaginary-axis tolerance.
  const Model<double> model(load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/single.json"));
  const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 4);
  C(0, 0) = C(1, 1) = 1.0;
  Eigen::Vector4d q(0, 0, 1e-4, 1e-2);
  const Eigen::MatrixXd Q = q.asDiagonal(), R = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  const Kalman<double> k = lqe(lin.A, C, Q, R);
  // The CARE recomputed here, relative to its terms' size, and the gain from P.
  const Eigen::MatrixXd res = lin.A * k.P + k.P * lin.A.transpose() -
                              k.P * C.transpose() * R.inverse() * C * k.P + Q;
  CHECK(res.norm() <= 1e-12 * (k.P * C.transpose() * R.inverse() * C * k.P).norm());
  CHECK((k.gain - k.P * C.transpose() * R.inverse()).norm() <= 1e-12 * k.gain.norm());
  CHECK(Eigen::EigenSolver<Eigen::MatrixXd>(lin.A - k.gain * C).eigenvalues().real().maxCoeff() < -1.0);
}

TEST_CASE("lqe and dlqe: an undetectable pair and bad input name the argument") {
  Eigen::MatrixXd A(2, 2), C(1, 2), Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Identity(1, 1);
  A << 0, 1, 0, 0;
  C << 0, 1;  // the rate alone: the position, a marginal mode, is never seen
  const auto message = [](auto f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  CHECK(message([&] { lqe(A, C, Q, R); }).rfind("C: the measured outputs do not see the mode 0+0i", 0) == 0);
  Eigen::MatrixXd Ad(2, 2);
  Ad << 1, 0.1, 0, 1;
  CHECK(message([&] { dlqe(Ad, C, Q, R); }).rfind("C: the measured outputs do not see the mode 1+0i", 0) == 0);
  C << 1, 0;
  CHECK(message([&] { lqe(A, C, Q, MatrixX<double>::Constant(1, 1, -1.0)); }).rfind("R:", 0) == 0);
  CHECK(message([&] { lqe(A, C, MatrixX<double>(-Q), R); }).rfind("Q:", 0) == 0);
  CHECK(message([&] { lqe(A, MatrixX<double>::Zero(1, 3), Q, R); }).rfind("C: expected m x 2", 0) == 0);
}
