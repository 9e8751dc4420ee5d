// SPDX-License-Identifier: MIT
// place() (ipend/control/place.hpp): the double integrator's gain by hand, repeated poles, the
// eigenvalues of A − B K on pendulums of every option, and the gains of Octave's control package
// (place, SLICOT's Schur method) on the same linearizations; bad input names the argument.
#include <ipend/control/equilibria.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/control/place.hpp>

#include <cmath>
#include <complex>
#include <cstdio>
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
using Cx = std::complex<double>;

/// A pendulum on a cart of option combination k (every frame, angle and friction convention,
/// the input, weights, 1–3 links) with random parameters.
Description place_model(int k, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.3, 1.5);
  Description d;
  const Reference refs[] = {Reference::top, Reference::right, Reference::bottom, Reference::left};
  d.frame.reference = refs[k % 4];
  d.frame.direction = (k / 4) % 2 ? Direction::ccw : Direction::cw;
  d.angles = (k / 8) % 2 ? Angles::relative : Angles::absolute;
  d.friction = (k / 3) % 2 ? Friction::absolute : Friction::relative;
  d.input = k % 5 == 4 ? Input::acceleration : Input::force;
  d.cart.mass = U(rng);
  d.cart.damping = 0.2 * U(rng);
  const int n = 1 + k % 3;
  for (int i = 0; i < n; ++i) {
    LinkSpec l = rod(0.4 * U(rng), 0.6 * U(rng), 0.02 * U(rng));
    if (k % 2) l.com = 0.4 * l.length * U(rng);
    d.links.push_back(l);
  }
  if (k % 7 == 3) {
    d.links[0].weight.shape = Shape::point;
    d.links[0].weight.mass = 0.2;
    d.links[0].weight.position = 0.5 * d.links[0].length;
  }
  return d;
}

/// Requested poles for m states: distinct, stable, a complex pair in every third place.
Eigen::VectorXcd stable_poles(Eigen::Index m, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.5, 6.0);
  Eigen::VectorXcd p(m);
  for (Eigen::Index i = 0; i < m;) {
    if (i + 1 < m && i % 3 == 1) {
      const Cx z(-U(rng), U(rng));
      p(i++) = z;
      p(i++) = std::conj(z);
    } else {
      p(i++) = -U(rng);
    }
  }
  return p;
}

std::string octave_poles(const Eigen::VectorXcd& p) {
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (Eigen::Index i = 0; i < p.size(); ++i) s << (i ? " " : "") << "complex(" << p(i).real() << ", " << p(i).imag() << ")";
  return s.str() + "]";
}

}  // namespace

TEST_CASE("place: the double integrator's gain by hand - K = (p1 p2) and -(p1 + p2)") {
  // ẍ = u: A − B K has the characteristic polynomial s² + k₂ s + k₁ = (s − p₁)(s − p₂).
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const std::vector<std::pair<Cx, Cx>> cases = {
      {-1.0, -2.0}, {Cx(-1, 2), Cx(-1, -2)}, {-3.0, -3.0}, {0.5, -4.0}};
  for (const std::pair<Cx, Cx>& pair : cases) {
    const Cx p1 = pair.first, p2 = pair.second;
    CAPTURE(p1);
    CAPTURE(p2);
    Eigen::VectorXcd p(2);
    p << p1, p2;
    const Placement<double> r = place(A, B, p);
    CHECK(test::close(r.K(0, 0), (p1 * p2).real(), 1e-14, 1e-13));
    CHECK(test::close(r.K(0, 1), -(p1 + p2).real(), 1e-14, 1e-13));
    CHECK(r.placement_error < 1e-6);  // a double pole: O(sqrt(eps)) in the computed eigenvalues
  }
  // Scaled input b = 2: K halves.
  Eigen::VectorXcd p(2);
  p << -1.0, -2.0;
  CHECK(test::close(place(A, MatrixX<double>(2.0 * B), p).K(0, 0), 1.0, 1e-14, 1e-13));
}

TEST_CASE("place: a triple pole on the upright double pendulum - a Jordan chain") {
  Description d;
  d.cart.mass = 1.0;
  d.links = {rod(0.3, 0.4), rod(0.2, 0.3)};
  const Model<double> model(d);
  const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
  Eigen::VectorXcd p(6);
  p << -4.0, -4.0, -4.0, Cx(-2, 1), Cx(-2, -1), -6.0;
  const Placement<double> r = place(lin.A, lin.B, p);
  // The characteristic polynomial of A − B K is Π (s − p_i): compare its value at test points
  // (a triple root makes the eigenvalues themselves accurate only to ~eps^(1/3)).
  const Eigen::MatrixXd Acl = lin.A - lin.B * r.K;
  for (const Cx s : {Cx(0.5, 0.0), Cx(-1.0, 3.0), Cx(2.0, -1.0)}) {
    const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(6, 6) - Acl.cast<Cx>();
    Cx want(1.0);
    for (Eigen::Index i = 0; i < 6; ++i) want *= s - p(i);
    CAPTURE(s);
    CHECK(std::abs(M.determinant() - want) <= 1e-9 * std::abs(want));
  }
}

TEST_CASE("place: pendulums of every option - eigenvalues of A - B K are the poles - continuous and z-plane") {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int k = 0; k < 24; ++k) {
    const Model<double> model(place_model(k, rng));
    // Upright, downward, or up with the last link down.
    std::vector<bool> up(static_cast<std::size_t>(model.links()), k % 3 != 1);
    if (k % 3 == 2) up.back() = false;
    CAPTURE(k);
    const Linearization<double> lin = linearize(model, equilibrium(model, up).q);
    const Eigen::VectorXcd p = stable_poles(lin.A.rows(), rng);
    const Placement<double> r = place(lin.A, lin.B, p);
    const Eigen::VectorXcd got = Eigen::EigenSolver<Eigen::MatrixXd>(lin.A - lin.B * r.K).eigenvalues();
    worst = std::max(worst, detail::pole_mismatch(p, got));
    // z-plane: the poles e^(p Ts) of the zero-order-hold discretization.
    const DiscreteSystem<double> dsys = c2d(lin, 0.02);
    const Eigen::VectorXcd z = (p * 0.02).array().exp();
    const Placement<double> rd = place(dsys.A, dsys.B, z);
    worst = std::max(worst, detail::pole_mismatch(
                                z, Eigen::EigenSolver<Eigen::MatrixXd>(dsys.A - dsys.B * rd.K).eigenvalues()));
  }
  MESSAGE("place: worst relative eigenvalue error " << worst << " over 48 designs");
  CHECK(worst < 1e-8);
}

TEST_CASE("place: the gains of Octave's control package (place) to 1e-8 on the same linearizations") {
  if (!test::have_octave_control()) {
    test::skip_test("no octave-cli with the control package (Debian octave-control)");
    return;
  }
  std::mt19937 rng(29);
  std::ostringstream script;
  std::vector<Eigen::MatrixXd> ours;
  script << "pkg load control;\n";
  for (int k = 0; k < 16; ++k) {
    const Model<double> model(place_model(k, rng));
    const std::string at = k % 2 ? "downward" : "upright";
    Linearization<double> lin = linearize(model, equilibrium(model, at).q);
    const bool discrete = k % 4 == 3;
    Eigen::VectorXcd p = stable_poles(lin.A.rows(), rng);
    if (discrete) {
      const DiscreteSystem<double> d = c2d(lin, 0.1);  // z-poles spread over 0.55..0.95
      lin.A = d.A;
      lin.B = d.B;
      p = (p * 0.1).array().exp();
    }
    ours.push_back(place(lin.A, lin.B, p).K);
    script << "K = place(" << test::octave_matrix(lin.A) << ", " << test::octave_matrix(lin.B) << ", "
           << octave_poles(p) << ");\nprintf('%.17g\\n', K);\n";
  }
  const std::string dir = test::temp_path("place_octave");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/run.m") << script.str();
  REQUIRE(test::shell_status("cd '" + dir + "' && octave-cli --no-window-system --quiet run.m > out.txt 2>/dev/null") == 0);
  std::ifstream in(dir + "/out.txt");
  double worst = 0.0;
  for (const Eigen::MatrixXd& K : ours) {
    Eigen::RowVectorXd theirs(K.cols());
    for (Eigen::Index j = 0; j < K.cols(); ++j) REQUIRE(static_cast<bool>(in >> theirs(j)));
    worst = std::max(worst, (K - theirs).norm() / theirs.norm());
  }
  std::filesystem::remove_all(dir);
  MESSAGE("place vs Octave: " << ours.size() << " designs, worst relative difference of K " << worst);
  CHECK(worst < 1e-8);
}

TEST_CASE("place: bad input names the argument") {
  Eigen::MatrixXd A(2, 2), B(2, 1), B2(2, 2);
  A << 0, 1, 0, 0;
  B << 0, 1;
  B2.setIdentity();
  const auto message = [](auto f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  Eigen::VectorXcd p(2);
  p << Cx(-1, 1), Cx(-1, 2);
  CHECK(message([&] { place(A, B, p); }).rfind("poles: the complex pole -1+1i needs its conjugate", 0) == 0);
  p << -1.0, -2.0;
  CHECK(message([&] { place(A, B, Eigen::VectorXcd(Eigen::VectorXcd::Constant(3, -1.0))); })
            .rfind("poles: expected 2 (one per state), got 3", 0) == 0);
  CHECK(message([&] { place(A, B2, p); }).rfind("B: place handles one input", 0) == 0);
  Eigen::MatrixXd Bx(2, 1);
  Bx << 1, 0;  // the input pushes x only: ẋ = u never reaches the second state
  CHECK(message([&] { place(A, Bx, p); })
            .rfind("A, B: not controllable (controllable subspace of dimension 1 of 2)", 0) == 0);
  p << std::nan(""), -1.0;
  CHECK(message([&] { place(A, B, p); }).rfind("poles: entry 0 must be finite", 0) == 0);
}
