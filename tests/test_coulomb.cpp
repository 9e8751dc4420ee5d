// SPDX-License-Identifier: MIT
// Coulomb friction (docs/MODEL.md §4): Q_j(ω) = δ_j ω + c_j tanh(ω / v_c) on the joint rates of the
// viscous law. Checked against the dissipation function D = Σ_j ½ δ_j ω_j² + c_j v_c ln cosh(ω_j /
// v_c) of tests/lagrangian.hpp (its v-gradient by autodiff is the friction part of h), a cart-pole
// written out by hand, the power balance, the simulation's energy report, the model file and the
// exports. (The derivatives with Coulomb friction: test_derivatives.cpp's option combinations.)
#include <ipend/integration/simulate.hpp>
#include <ipend/io/equations.hpp>
#include <ipend/io/json.hpp>
#include <ipend/io/mjcf.hpp>
#include <ipend/model/friction.hpp>

#include "lagrangian.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// Option combination `combo` of an n-link chain with Coulomb friction on every joint.
Description coulomb_options(int n, int combo) {
  Description d = option_combination(n, combo, 50u + static_cast<unsigned>(n), {});
  d.coulomb_velocity = 0.3;
  d.cart.coulomb = 0.8;
  for (std::size_t i = 0; i < d.links.size(); ++i) d.links[i].coulomb = 0.03 * double(1 + i % 2);
  return d;
}

/// ∂D/∂v of the independent dissipation function, by autodiff.
Eigen::VectorXd dissipation_gradient(const Description& d, const Eigen::VectorXd& q,
                                     const Eigen::VectorXd& v) {
  Eigen::Matrix<AD, Eigen::Dynamic, 1> vs(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) vs(i) = AD(v(i), v.size(), i);
  return Lagrangian<AD>{d}.dissipation(q, vs).derivatives();
}

}  // namespace

TEST_CASE("coulomb: the law of one joint is the derivative of its dissipation") {
  Description d = coulomb_options(3, 0);
  const Model<double> model(d);
  REQUIRE(model.has_coulomb());
  const double vc = d.coulomb_velocity;
  for (int j = 0; j <= 3; ++j) {
    const double delta = j == 0 ? d.cart.damping : d.links[std::size_t(j - 1)].damping;
    const double c = j == 0 ? d.cart.coulomb : d.links[std::size_t(j - 1)].coulomb;
    for (double omega : {-2.5, -0.05, 0.0, 0.01, 0.7, 40.0}) {
      // Q = d/dω (½ δ ω² + c v_c ln cosh(ω / v_c)), by autodiff of the function itself.
      const AD w(omega, 1, 0);
      const AD D = 0.5 * delta * w * w + c * vc * AD(log(AD(cosh(AD(w / vc)))));
      INFO("joint " << j << ", omega " << omega);
      CHECK(friction_force(model, j, omega) == doctest::Approx(D.derivatives()(0)).epsilon(1e-14));
      // The slope against a central difference of the force (step small against v_c).
      const double step = 1e-6;
      const double slope =
          (friction_force(model, j, omega + step) - friction_force(model, j, omega - step)) /
          (2 * step);
      CHECK(friction_slope(model, j, omega) == doctest::Approx(slope).epsilon(1e-7));
    }
    // Dry friction: it stays near c for any rate well above v_c, and flips sign with the rate.
    CHECK(friction_force(model, j, 100 * vc) - delta * 100 * vc == doctest::Approx(c));
    CHECK(friction_force(model, j, -0.5) == -friction_force(model, j, 0.5));
  }
  // Without Coulomb coefficients the law is the viscous one, bit for bit.
  Description viscous = d;
  viscous.cart.coulomb = 0;
  for (LinkSpec& l : viscous.links) l.coulomb = 0;
  const Model<double> plain(viscous);
  CHECK(!plain.has_coulomb());
  CHECK(friction_force(plain, 2, 0.37) == plain.damping()(2) * 0.37);
  CHECK(friction_slope(plain, 2, 0.37) == plain.damping()(2));
}

TEST_CASE("coulomb: a cart-pole with dry friction written out by hand") {
  // Top/cw, absolute angles: x_c = x + l sin φ, y_c = l cos φ. Euler–Lagrange with the
  // dissipation above:
  //   (m0 + m1) ẍ + m1 l cos φ φ̈ − m1 l sin φ φ̇² + δ0 ẋ + c0 tanh(ẋ/v_c) = F
  //   m1 l cos φ ẍ + (J + m1 l²) φ̈ − m1 g l sin φ + δ1 φ̇ + c1 tanh(φ̇/v_c) = 0
  Description d;
  d.cart.mass = 1.3;
  d.cart.damping = 0.2;
  d.cart.coulomb = 1.7;
  d.coulomb_velocity = 0.05;
  LinkSpec l = rod(0.4, 0.6, 0.01);
  l.com = 0.25;
  l.inertia = 0.011;
  l.coulomb = 0.06;
  d.links = {l};
  const Model<double> model(d);
  Data<double> data(model);
  std::mt19937 rng(61);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_vector(2, 3.0, rng), v = random_vector(2, 0.2, rng),
                          a = random_vector(2, 2.0, rng);
    const double F = 3.0 * (k % 3 - 1), m0 = 1.3, m1 = 0.4, c = 0.25, J = 0.011, g = 9.81;
    const double cs = std::cos(q(1)), sn = std::sin(q(1));
    Eigen::Matrix2d M;
    M << m0 + m1, m1 * c * cs, m1 * c * cs, J + m1 * c * c;
    const Eigen::Vector2d h(-m1 * c * sn * v(1) * v(1) + 0.2 * v(0) + 1.7 * std::tanh(v(0) / 0.05),
                            -m1 * g * c * sn + 0.01 * v(1) + 0.06 * std::tanh(v(1) / 0.05));
    // Cramer's rule for the 2 × 2 system M q̈ = (F, 0) − h.
    const Eigen::Vector2d r = Eigen::Vector2d(F, 0) - h;
    const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
    const Eigen::Vector2d qdd((r(0) * M(1, 1) - M(0, 1) * r(1)) / det,
                              (M(0, 0) * r(1) - M(1, 0) * r(0)) / det);
    INFO("q " << q.transpose() << " v " << v.transpose());
    IPEND_CHECK_CLOSE(bias_forces(model, data, q, v), h, 1e-13, 1e-12);
    IPEND_CHECK_CLOSE(bias_forces_rnea(model, data, q, v), h, 1e-13, 1e-12);
    IPEND_CHECK_CLOSE(rnea(model, data, q, v, a), Eigen::Vector2d(M * a + h), 1e-13, 1e-12);
    IPEND_CHECK_CLOSE(forward_dynamics(model, data, q, v, F), qdd, 1e-12, 1e-11);
    IPEND_CHECK_CLOSE(closed_form_dynamics(model, data, q, v, F), qdd, 1e-12, 1e-11);
    IPEND_CHECK_CLOSE(aba(model, data, q, v, F), qdd, 1e-12, 1e-11);
    IPEND_CHECK_CLOSE(forward_dynamics_crba(model, data, q, v, F), qdd, 1e-12, 1e-11);
  }
}

TEST_CASE("coulomb: the friction part of h is the dissipation's gradient in every option") {
  std::mt19937 rng(62);
  int checked = 0;
  for (int n : {1, 2, 3, 6})
    for (int combo = 0; combo < 32; ++combo) {
      const Description d = coulomb_options(n, combo);
      Description bare_d = d;
      bare_d.cart.damping = bare_d.cart.coulomb = 0;
      for (LinkSpec& l : bare_d.links) l.damping = l.coulomb = 0;
      const Model<double> model(d), bare(bare_d);
      Data<double> data(model), bare_data(bare);
      // Rates of the order of v_c and beyond: the law's steep part and its saturation.
      const Eigen::VectorXd q = random_vector(n + 1, 2.0, rng), v = random_vector(n + 1, 1.0, rng);
      const Eigen::VectorXd expected = dissipation_gradient(d, q, v);
      INFO("n = " << n << ", " << describe_options(d));
      const Eigen::VectorXd lagrangian = bias_forces(model, data, q, v) - bias_forces(bare, bare_data, q, v);
      const Eigen::VectorXd newton_euler =
          bias_forces_rnea(model, data, q, v) - bias_forces_rnea(bare, bare_data, q, v);
      IPEND_CHECK_CLOSE(lagrangian, expected, 1e-12, 1e-10);
      IPEND_CHECK_CLOSE(newton_euler, expected, 1e-12, 1e-10);
      // The power the friction takes: vᵀ ∂D/∂v = Σ_j ω_j Q_j (ω linear in v).
      CHECK(friction_power(model, v) == doctest::Approx(v.dot(expected)).epsilon(1e-12));
      CHECK(friction_power(model, v) > 0);
      // The forward dynamics agree: ABA, CRBA + Cholesky and, for n ≤ 2, the closed form.
      const double u = 1.5;
      const Eigen::VectorXd reference = forward_dynamics_crba(model, data, q, v, u);
      IPEND_CHECK_CLOSE(aba(model, data, q, v, u), reference, 1e-11, 1e-10);
      if (n <= closed_form_max_links)
        IPEND_CHECK_CLOSE(closed_form_dynamics(model, data, q, v, u), reference, 1e-11, 1e-10);
      ++checked;
    }
  CHECK(checked == 128);
}

TEST_CASE("coulomb: power balance d(T+V)/dt = F xdot - v'dD/dv for both inputs") {
  std::mt19937 rng(63);
  double worst_seen = 0;
  for (int n : {1, 2, 3})
    for (int combo = 0; combo < 32; ++combo)
      for (Input input : {Input::force, Input::acceleration}) {
        Description d = coulomb_options(n, combo);
        d.input = input;
        const Model<double> model(d);
        Data<double> data(model);
        const int nv = model.nv();
        const Eigen::VectorXd q = random_vector(nv, 3.0, rng), v = random_vector(nv, 1.0, rng);
        Eigen::Matrix<AD, Eigen::Dynamic, 1> qs(nv), vs(nv);
        for (int i = 0; i < nv; ++i) {
          qs(i) = AD(q(i), 2 * nv, i);
          vs(i) = AD(v(i), 2 * nv, nv + i);
        }
        AD T, V;
        Lagrangian<AD>{d}.energies(qs, vs, T, V);
        const Eigen::VectorXd grad = (T + V).derivatives();
        const double loss = v.dot(dissipation_gradient(d, q, v));
        const Eigen::VectorXd qdd = forward_dynamics(model, data, q, v, 0.8);
        const double dEdt = grad.head(nv).dot(v) + grad.tail(nv).dot(qdd);
        const double scale =
            grad.cwiseAbs().dot((Eigen::VectorXd(2 * nv) << v, qdd).finished().cwiseAbs());
        INFO("n = " << n << ", " << describe_options(d));
        CHECK(std::abs(dEdt - (data.force * v(0) - loss)) <= 1e-12 * scale);
        worst_seen = std::max(worst_seen, std::abs(dEdt - (data.force * v(0) - loss)) / scale);
      }
  MESSAGE("largest |dE/dt − (F ẋ − vᵀ∂D/∂v)| / Σ|terms|: " << worst_seen);
}

TEST_CASE("coulomb: the energy report balances a run with dry friction") {
  Description d = load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json");
  d.cart.coulomb = 0.5;
  d.links[0].coulomb = 0.02;
  d.links[1].coulomb = 0.01;
  d.coulomb_velocity = 0.05;
  const Model<double> model(d);
  SimulationOptions o;
  o.t_end = 3.0;
  o.dt = 0.01;
  o.rtol = o.atol = 1e-10;
  o.energy_balance = true;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(6);
  z0(1) = 0.4;
  z0(3) = 0.5;
  double e0 = 0, drift = 0, balance = 0, dissipated = 0;
  bool first = true;
  simulate(model, z0, InputSignal::sine(0.5, 0.7), o, [&](const Sample& s) {
    const double e = s.kinetic + s.potential;
    if (first) e0 = e;
    first = false;
    drift = std::max(drift, std::abs(e - e0));
    balance = std::max(balance, std::abs(e - e0 + s.dissipated - s.work));
    dissipated = s.dissipated;
  });
  MESSAGE("max |E − E0| " << drift << " J, dissipated " << dissipated << " J, balance " << balance);
  CHECK(dissipated > 0.1);
  CHECK(balance < 1e-6 * drift);
}

TEST_CASE("coulomb: model file fields - defaults - round trip - bad values") {
  const std::string text = R"({"coulomb_velocity": 0.02, "cart": {"mass": 1, "coulomb": 2.5},
    "links": [{"mass": 0.2, "length": 0.5, "coulomb": 0.04}]})";
  const Description d = parse_model(parse_json(text));
  CHECK(d.coulomb_velocity == 0.02);
  CHECK(d.cart.coulomb == 2.5);
  CHECK(d.links[0].coulomb == 0.04);
  const nlohmann::json j = to_json(d);
  CHECK(j.at("coulomb_velocity") == 0.02);
  CHECK(j.at("cart").at("coulomb") == 2.5);
  CHECK(j.at("links")[0].at("coulomb") == 0.04);
  const Description back = parse_model(j);
  CHECK(back.cart.coulomb == d.cart.coulomb);
  CHECK(back.links[0].coulomb == d.links[0].coulomb);
  CHECK(back.coulomb_velocity == d.coulomb_velocity);
  // Defaults: no Coulomb friction, v_c = 0.01, and a viscous model's file has no Coulomb keys.
  const Description plain =
      parse_model(parse_json(R"({"cart": {"mass": 1}, "links": [{"mass": 0.2, "length": 0.5}]})"));
  CHECK(plain.cart.coulomb == 0.0);
  CHECK(plain.links[0].coulomb == 0.0);
  CHECK(plain.coulomb_velocity == 0.01);
  const std::string dumped = to_json(plain).dump();
  CHECK(dumped.find("coulomb") == std::string::npos);
  // Bad values name the field.
  const auto refuse = [](const std::string& json, const std::string& field) {
    INFO(json);
    CHECK_THROWS_WITH_AS(parse_model(parse_json(json)), doctest::Contains(field.c_str()),
                         InvalidArgument);
  };
  refuse(R"({"cart": {"mass": 1, "coulomb": -1}, "links": [{"mass": 1, "length": 1}]})",
         "cart.coulomb: must be >= 0, got -1");
  refuse(R"({"cart": {"mass": 1}, "links": [{"mass": 1, "length": 1, "coulomb": "dry"}]})",
         "links[0].coulomb");
  refuse(R"({"coulomb_velocity": 0, "cart": {"mass": 1}, "links": [{"mass": 1, "length": 1}]})",
         "coulomb_velocity: must be > 0, got 0");
  refuse(R"({"cart": {"mass": 1, "coloumb": 1}, "links": [{"mass": 1, "length": 1}]})",
         "coloumb");
  Description nan = d;
  nan.links[0].coulomb = std::nan("");
  CHECK_THROWS_WITH_AS(Model<double>{nan}, doctest::Contains("links[0].coulomb"), InvalidArgument);
  nan = d;
  nan.coulomb_velocity = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(Model<double>{nan}, doctest::Contains("coulomb_velocity"), InvalidArgument);
}

TEST_CASE("coulomb: MJCF export refuses dry friction and names the field") {
  Description d = bogdanov();
  CHECK_NOTHROW(to_mjcf(d));
  d.links[1].coulomb = 0.01;
  CHECK_THROWS_WITH_AS(to_mjcf(d), doctest::Contains("links[1].coulomb"), InvalidArgument);
  d.links[1].coulomb = 0;
  d.cart.coulomb = 1;
  CHECK_THROWS_WITH_AS(to_mjcf(d), doctest::Contains("cart.coulomb"), InvalidArgument);
}

TEST_CASE("coulomb: the equations print the tanh law in text and LaTeX") {
  Description d;
  d.cart.mass = 1;
  d.cart.damping = 0.2;
  d.cart.coulomb = 0.8;
  d.coulomb_velocity = 0.25;
  d.links = {rod(0.2, 0.5, 0.01)};
  d.links[0].coulomb = 0.04;
  const Model<double> model(d);
  EquationOptions o;
  o.symbolic = true;
  const std::string text = equations(model, o);
  CHECK(text.find("δ₀ ẋ + c₀ tanh(ẋ/v_c)") != std::string::npos);
  CHECK(text.find("c₁ tanh(θ̇₁/v_c)") != std::string::npos);
  o.symbolic = false;
  const std::string numbers = equations(model, o);
  CHECK(numbers.find("0.8 tanh(ẋ/0.25)") != std::string::npos);
  CHECK(numbers.find("0.04 tanh(θ̇₁/0.25)") != std::string::npos);
  o.symbolic = true;
  o.format = EquationFormat::latex;
  const std::string latex = equations(model, o);
  CHECK(latex.find("c_{0} \\tanh(\\dot{x}/v_{c})") != std::string::npos);
  // A viscous model prints no tanh.
  d.cart.coulomb = 0;
  d.links[0].coulomb = 0;
  o.format = EquationFormat::text;
  CHECK(equations(Model<double>(d), o).find("tanh") == std::string::npos);
}
