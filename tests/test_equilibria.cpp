// SPDX-License-Identifier: MIT
// Equilibria: names, their angles in every frame (docs/MODEL.md §2, §6), that they are rest points
// with the links straight up or down (kinematics), and the count of unstable modes against the
// inertia theorem: with M > 0 and damping D ≥ 0, M s² + D s + K has as many right-half-plane
// roots as K (the potential's Hessian) has negative eigenvalues; here V = Σ w_i cos φ_i with
// w_i > 0, so K = diag(−w_i cos φ_i*) and the count is the number of links pointing up.
#include <ipend/control/equilibria.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE("equilibria: 2^n of them - named - upright first and downward last") {
  const Model<double> one(chain(1)), two(chain(2)), three(chain(3));
  const std::vector<Equilibrium<double>> e1 = equilibria(one), e2 = equilibria(two),
                                         e3 = equilibria(three);
  REQUIRE(e1.size() == 2);
  REQUIRE(e2.size() == 4);
  REQUIRE(e3.size() == 8);
  CHECK(e1[0].name == "upright");
  CHECK(e1[1].name == "downward");
  CHECK(e2[0].name == "upright");
  CHECK(e2[1].name == "down-up");
  CHECK(e2[2].name == "up-down");
  CHECK(e2[3].name == "downward");
  CHECK(e3[5].name == "down-up-down");
  CHECK(parse_equilibrium_name("up-down", 2) == std::vector<bool>{true, false});
  CHECK(parse_equilibrium_name("up-up", 2) == std::vector<bool>{true, true});
  CHECK(equilibrium_name({true, true}) == "upright");
  CHECK_THROWS_WITH_AS(parse_equilibrium_name("up-sideways", 2),
                       "equilibrium: unknown equilibrium 'up-sideways' (expected upright, "
                       "downward, or up/down per link like up-down)",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(parse_equilibrium_name("up-down-up", 2),
                       "equilibrium: 'up-down-up' names 3 links, the model has 2", InvalidArgument);
  CHECK_THROWS_AS(equilibria(Model<double>(chain(13))), InvalidArgument);
}

TEST_CASE("equilibria: angles in the model's frame (docs/MODEL.md §2 and §6 examples)") {
  Description d = chain(2);
  d.frame = {Reference::bottom, Direction::cw};
  Model<double> m(d);
  CHECK(equilibrium_state(m, {true, true})(1) == doctest::Approx(EIGEN_PI));
  CHECK(equilibrium_state(m, {false, false})(1) == doctest::Approx(0.0));
  d.frame = {Reference::right, Direction::ccw};
  CHECK(equilibrium_state(Model<double>(d), {true, true})(1) == doctest::Approx(EIGEN_PI / 2));
  d.frame = {Reference::top, Direction::cw};
  d.angles = Angles::relative;
  const Eigen::VectorXd q = equilibrium_state(Model<double>(d), {true, false});
  CHECK(q(1) == doctest::Approx(0.0));
  CHECK(q(2) == doctest::Approx(EIGEN_PI));
}

TEST_CASE("equilibria: rest points with links straight up/down - unstable modes = links up") {
  for (const Frame& f : all_frames())
    for (const bool relative : {false, true})
      for (const bool frictionless : {false, true}) {
        Description d = chain(3, 21);
        d.frame = f;
        if (relative) d.angles = Angles::relative;
        if (frictionless) {
          d.cart.damping = 0;
          for (LinkSpec& l : d.links) l.damping = 0;
        }
        const Model<double> model(d);
        Data<double> data(model);
        for (const Equilibrium<double>& e : equilibria(model)) {
          INFO(name(f) << (relative ? " relative " : " absolute ") << e.name);
          const Eigen::VectorXd qdd =
              forward_dynamics(model, data, e.q, Eigen::VectorXd::Zero(4), 0.0);
          CHECK(qdd.norm() < 1e-12);
          positions(model, data, e.q);
          int ups = 0;
          for (int i = 0; i < 3; ++i) {
            const Eigen::Vector2d dir = data.pivots.col(i + 1) - data.pivots.col(i);
            CHECK(std::abs(dir(0)) < 1e-12);
            CHECK((dir(1) > 0) == static_cast<bool>(e.up[static_cast<std::size_t>(i)]));
            ups += e.up[static_cast<std::size_t>(i)] ? 1 : 0;
          }
          CHECK(e.unstable_modes == ups);
          CHECK(e.stable == (ups == 0));
          CHECK(e.marginal_modes == (frictionless ? 2 + 2 * (3 - ups) : 1));
          CHECK(e.q(0) == 0.0);
          for (int i = 1; i <= 3; ++i) CHECK((e.q(i) > -EIGEN_PI && e.q(i) <= EIGEN_PI + 1e-15));
        }
      }
}

TEST_CASE(
    "equilibria: single pendulum eigenvalues frictionless: ±sqrt(Mt·mgc/Δ) up and ±i·that down") {
  // Frictionless single cart-pole (see test_linearize's closed form): eliminating ẍ,
  // (Io − (mc)²/Mt) θ̈ = k·mgc θ, so λ² = k·mgc·Mt/Δ with Δ = Mt·Io − (mc)².
  const double m0 = 1.0, m = 0.1, L = 1.0, g = 9.8, c = L / 2;
  Description d;
  d.gravity = g;
  d.cart.mass = m0;
  d.links = {rod(m, L)};
  const double Mt = m0 + m, Io = m * L * L / 3, Dl = Mt * Io - m * c * m * c;
  const double w = std::sqrt(m * g * c * Mt / Dl);
  const Model<double> model(d);
  const Equilibrium<double> up = equilibrium(model, "upright"),
                            down = equilibrium(model, "downward");
  CHECK(up.eigenvalues(0).real() == doctest::Approx(w).epsilon(1e-12));
  CHECK(up.eigenvalues(3).real() == doctest::Approx(-w).epsilon(1e-12));
  CHECK(down.eigenvalues.imag().maxCoeff() == doctest::Approx(w).epsilon(1e-12));
  CHECK(down.eigenvalues.real().cwiseAbs().maxCoeff() < 1e-7);
  CHECK(down.unstable_modes == 0);
  CHECK(down.marginal_modes == 4);
}
