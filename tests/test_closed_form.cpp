// SPDX-License-Identifier: MIT
// closed_form_dynamics (n ≤ 2, the default forward dynamics there) against the two independent
// O(n) / O(n³) algorithms, aba and CRBA + RNEA + Cholesky, for every model option, frame and
// weight shape; its Lagrangian constants against a hand derivation; its scalar types and errors.
#include <ipend/algorithm/closed_form.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// Every option of the model that changes the equations, with a weight on the last link.
Description variant(int n, int option, const Frame& frame, Shape shape) {
  Description d = chain(n, static_cast<unsigned>(31 * n + option));
  d.frame = frame;
  switch (option) {
    case 1:
      d.angles = Angles::relative;
      break;
    case 2:
      d.friction = Friction::absolute;
      break;
    case 3:
      d.angles = Angles::relative;
      d.friction = Friction::absolute;
      break;
    case 4:
      d.input = Input::acceleration;
      break;
    case 5:
      d.simplified = true;
      break;
    case 6:
      d.input = Input::acceleration;
      d.angles = Angles::relative;
      d.friction = Friction::absolute;
      break;
    case 7:
      d.simplified = true;
      d.angles = Angles::relative;
      break;
    default:
      break;
  }
  WeightSpec& w = d.links.back().weight;
  w.shape = shape;
  if (shape != Shape::none) {
    w.mass = 0.15;
    w.radius = 0.04;
    w.height = 0.03;
    w.inertia = 1e-4;
  }
  return d;
}

}  // namespace

TEST_CASE(
    "closed form: q'' and cart force equal aba and CRBA + Cholesky for every option frame and weight") {
  std::mt19937 rng(41);
  const Shape shapes[] = {Shape::none, Shape::sphere, Shape::custom};
  double worst_aba = 0.0, worst_crba = 0.0;
  int cases = 0;
  for (int n = 1; n <= closed_form_max_links; ++n)
    for (int option = 0; option < 8; ++option)
      for (const Frame& frame : all_frames())
        for (Shape shape : shapes) {
          const Description d = variant(n, option, frame, shape);
          const Model<double> model(d);
          Data<double> dc(model), da(model), dr(model);
          for (int k = 0; k < 4; ++k) {
            const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng),
                                  v = random_vector(n + 1, 4.0, rng);
            const double u = std::uniform_real_distribution<double>(-5.0, 5.0)(rng);
            const Eigen::VectorXd c = closed_form_dynamics(model, dc, q, v, u);
            const Eigen::VectorXd a = aba(model, da, q, v, u);
            const Eigen::VectorXd r = forward_dynamics_crba(model, dr, q, v, u);
            INFO("n = " << n << ", option " << option << ", frame " << name(frame));
            worst_aba = std::max(worst_aba, worst(c, a, 1e-12, 1e-12));
            worst_crba = std::max(worst_crba, worst(c, r, 1e-12, 1e-12));
            CHECK(close(dc.force, dr.force, 1e-12, 1e-12));
            ++cases;
          }
        }
  INFO(cases << " cases; worst scaled error vs aba " << worst_aba << ", vs CRBA " << worst_crba);
  CHECK(worst_aba <= 1.0);
  CHECK(worst_crba <= 1.0);
}

TEST_CASE("closed form: Lagrangian constants of two uniform rods on a cart - derived by hand") {
  // Rods m1 = 0.4, L1 = 0.6 and m2 = 0.3, L2 = 0.5 (CoG at the middle, J = m L² / 12):
  // β1 = m1 L1/2 + L1 m2, β2 = m2 L2/2, α1 = m1 L1²/3 + L1² m2, α2 = m2 L2²/3.
  Description d;
  d.cart.mass = 1.0;
  d.links = {rod(0.4, 0.6), rod(0.3, 0.5)};
  const Model<double> model(d);
  CHECK(model.beta()(1) == doctest::Approx(0.4 * 0.3 + 0.6 * 0.3).epsilon(1e-15));
  CHECK(model.beta()(2) == doctest::Approx(0.3 * 0.25).epsilon(1e-15));
  CHECK(model.alpha()(1) == doctest::Approx(0.4 * 0.36 / 3.0 + 0.36 * 0.3).epsilon(1e-15));
  CHECK(model.alpha()(2) == doctest::Approx(0.3 * 0.25 / 3.0).epsilon(1e-15));
  // At rest and upright, M q'' = (F, 0, 0): with θ = 0 the links only feel the cart's push.
  Data<double> data(model);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Eigen::VectorXd a = closed_form_dynamics(model, data, zero, zero, 1.0);
  const Eigen::VectorXd expected =
      crba(model, data, zero).ldlt().solve(Eigen::Vector3d(1.0, 0.0, 0.0));
  IPEND_CHECK_CLOSE(a, expected, 1e-15, 1e-14);
}

TEST_CASE_TEMPLATE("closed form: every scalar type agrees with double CRBA + Cholesky", Scalar,
                   IPEND_SCALARS) {
  std::mt19937 rng(42);
  for (int n = 1; n <= 2; ++n)
    for (int option = 0; option < 8; ++option) {
      const Description d =
          variant(n, option, all_frames()[static_cast<std::size_t>(option)], Shape::sphere);
      const Model<double> reference(d);
      Data<double> dr(reference);
      const Model<Scalar> model(d);
      Data<Scalar> data(model);
      const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
      const Eigen::VectorXd r = forward_dynamics_crba(reference, dr, q, v, 0.8);
      const auto& c = closed_form_dynamics(model, data, as<Scalar>(q), as<Scalar>(v), Scalar(0.8));
      INFO("n = " << n << ", option " << option);
      IPEND_CHECK_CLOSE(c, r, tolerance<Scalar>() * 10, tolerance<Scalar>() * 10);
      CHECK(close(value_of(data.force), dr.force, tolerance<Scalar>() * 10,
                  tolerance<Scalar>() * 10));
    }
}

TEST_CASE("closed form: forward_dynamics uses it for n <= 2 at run-time and compile-time n") {
  std::mt19937 rng(43);
  const Description d = variant(2, 3, all_frames()[5], Shape::sphere);
  const Model<double> dynamic(d);
  const Model<double, 2> fixed(d);
  Data<double> dd(dynamic), dc(dynamic);
  Data<double, 2> df(fixed);
  const Eigen::Vector3d q = random_vector(3, 3.0, rng), v = random_vector(3, 2.0, rng);
  const Eigen::VectorXd c = closed_form_dynamics(dynamic, dc, q, v, 0.4);
  // Bit-identical: the same function runs.
  CHECK((forward_dynamics(dynamic, dd, q, v, 0.4) - c).cwiseAbs().maxCoeff() == 0.0);
  CHECK((forward_dynamics(fixed, df, q, v, 0.4) - c).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("closed form: more than two links and bad input throw naming the argument") {
  const Model<double> three(chain(3));
  Data<double> d3(three);
  const Eigen::Vector4d z4 = Eigen::Vector4d::Zero();
  CHECK_THROWS_WITH_AS(closed_form_dynamics(three, d3, z4, z4, 0.0),
                       "links: closed_form_dynamics covers at most 2 links, got 3",
                       InvalidArgument);
  const Model<double> model(chain(2));
  Data<double> data(model);
  const Eigen::Vector3d q = Eigen::Vector3d::Zero();
  CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, q, q, std::nan("")),
                       "u: must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, Eigen::Vector2d::Zero(), q, 0.0),
                       "q: expected 3 entries, got 2", InvalidArgument);
  const Eigen::Vector3d bad(0.0, 0.0, -INFINITY);
  CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, q, bad, 0.0),
                       "v[2]: must be finite, got -inf", InvalidArgument);
  CHECK_THROWS_WITH_AS(
      closed_form_dynamics(model, data, Eigen::Vector3d(std::nan(""), 0.0, 0.0), q, 0.0),
      "q[0]: must be finite, got nan", InvalidArgument);
}

TEST_CASE_TEMPLATE(
    "closed form: a NaN or infinity in any argument is named - for every option and frame", Scalar,
    double, float) {
  // Every entry of q, v and u, for every option and frame, with and without damping, at rest
  // (q = 0: aligned links, vanishing sines) and at a random state.
  using V = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  std::mt19937 rng(47);
  const double bad_values[] = {std::nan(""), INFINITY, -INFINITY};
  int cases = 0;
  for (int n = 1; n <= closed_form_max_links; ++n)
    for (int option = 0; option < 8; ++option)
      for (const Frame& frame : all_frames())
        for (bool frictionless : {false, true}) {
          Description d = variant(n, option, frame, Shape::none);
          if (frictionless) {
            d.cart.damping = 0.0;
            for (LinkSpec& l : d.links) l.damping = 0.0;
          }
          const Model<Scalar> model(d);
          Data<Scalar> data(model);
          for (bool at_rest : {false, true}) {
            const V q0 =
                at_rest ? V(V::Zero(n + 1)) : V(random_vector(n + 1, 3.0, rng).cast<Scalar>());
            const V v0 =
                at_rest ? V(V::Zero(n + 1)) : V(random_vector(n + 1, 3.0, rng).cast<Scalar>());
            INFO("n = " << n << ", option " << option << ", frame " << name(frame)
                        << (frictionless ? ", frictionless" : "") << (at_rest ? ", at rest" : ""));
            CHECK_NOTHROW(closed_form_dynamics(model, data, q0, v0, Scalar(0.3)));
            for (double b : bad_values) {
              const std::string got = "must be finite, got " + format_number(b);
              CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, q0, v0, Scalar(b)),
                                   ("u: " + got).c_str(), InvalidArgument);
              for (int i = 0; i <= n; ++i) {
                V q = q0, v = v0;
                q(i) = Scalar(b);
                v(i) = Scalar(b);
                const std::string index = "[" + std::to_string(i) + "]: ";
                CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, q, v0, Scalar(0.3)),
                                     ("q" + index + got).c_str(), InvalidArgument);
                CHECK_THROWS_WITH_AS(closed_form_dynamics(model, data, q0, v, Scalar(0.3)),
                                     ("v" + index + got).c_str(), InvalidArgument);
                cases += 2;
              }
            }
          }
        }
  // 8 options × 8 frames × 2 dampings × 2 states × 3 values × (q and v at 2 + 3 indices).
  CHECK(cases == 8 * 8 * 2 * 2 * 3 * 2 * (2 + 3));
}
