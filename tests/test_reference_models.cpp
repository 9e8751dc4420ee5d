// SPDX-License-Identifier: MIT
// M(q) and h(q, v) against closed forms: Bogdanov's double pendulum (docs/MODEL.md §8), Gymnasium's
// CartPole, and a single cart-pole with friction derived by hand below.
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE_TEMPLATE("Bogdanov double pendulum: M and gravity terms", Scalar, IPEND_SCALARS) {
  const Model<Scalar> model(bogdanov());
  Data<Scalar> data(model);
  const double m0 = 1.5, m1 = 0.5, m2 = 0.75, L1 = 0.5, L2 = 0.75, g = 9.81;
  const double d1 = m0 + m1 + m2, d2 = (m1 / 2 + m2) * L1, d3 = m2 * L2 / 2,
               d4 = (m1 / 3 + m2) * L1 * L1, d5 = m2 * L1 * L2 / 2, d6 = m2 * L2 * L2 / 3;
  std::mt19937 rng(7);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_vector(3, 3.0, rng);
    const double t1 = q(1), t2 = q(2);
    Eigen::Matrix3d M;
    M << d1, d2 * std::cos(t1), d3 * std::cos(t2), d2 * std::cos(t1), d4, d5 * std::cos(t1 - t2),
        d3 * std::cos(t2), d5 * std::cos(t1 - t2), d6;
    const Eigen::Vector3d G(0.0, -(m1 / 2 + m2) * L1 * g * std::sin(t1), -m2 * L2 * g / 2 * std::sin(t2));
    IPEND_CHECK_CLOSE(crba(model, data, as<Scalar>(q)), M, tolerance<Scalar>(), tolerance<Scalar>());
    IPEND_CHECK_CLOSE(gravity_forces(model, data, as<Scalar>(q)), G, tolerance<Scalar>() * 10, tolerance<Scalar>());
  }
}

TEST_CASE_TEMPLATE("Gymnasium CartPole: accelerations equal Gymnasium's equations", Scalar, IPEND_SCALARS) {
  // Gymnasium cartpole.py: masscart 1.0, masspole 0.1, length 0.5 (half the pole), g 9.8.
  Description d;
  d.gravity = 9.8;
  d.cart.mass = 1.0;
  d.links = {rod(0.1, 1.0)};
  const Model<Scalar> model(d);
  Data<Scalar> data(model);
  const double mc = 1.0, mp = 0.1, l = 0.5, g = 9.8, total = mc + mp, pml = mp * l;
  std::mt19937 rng(3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_vector(2, 1.0, rng), v = random_vector(2, 2.0, rng);
    const double F = (k % 2 ? 10.0 : -10.0) * (k / 20.0), th = q(1), thd = v(1);
    const double temp = (F + pml * thd * thd * std::sin(th)) / total;
    const double thacc =
        (g * std::sin(th) - std::cos(th) * temp) / (l * (4.0 / 3.0 - mp * std::cos(th) * std::cos(th) / total));
    const double xacc = temp - pml * thacc * std::cos(th) / total;
    const Eigen::Vector2d expected(xacc, thacc);
    IPEND_CHECK_CLOSE(forward_dynamics(model, data, as<Scalar>(q), as<Scalar>(v), Scalar(F)), expected,
                      tolerance<Scalar>() * 10, tolerance<Scalar>() * 10);
  }
}

TEST_CASE_TEMPLATE("single cart-pole with friction - derived by hand", Scalar, IPEND_SCALARS) {
  // CoG (x + c sinθ, c cosθ): T = ½(m0+m)ẋ² + m c ẋ θ̇ cosθ + ½(J + m c²)θ̇², V = m g c cosθ,
  // D = ½δ0ẋ² + ½δ1θ̇². Euler–Lagrange:
  //   (m0+m)ẍ + m c cosθ θ̈ − m c sinθ θ̇² + δ0 ẋ = F
  //   m c cosθ ẍ + (J + m c²) θ̈ − m g c sinθ + δ1 θ̇ = 0
  const double m0 = 0.7, m = 0.3, L = 0.6, c = 0.25, J = 0.011, d0 = 0.4, d1 = 0.02, g = 9.81;
  Description d;
  d.cart = {m0, d0};
  LinkSpec link = rod(m, L, d1);
  link.com = c;
  link.inertia = J;
  d.links = {link};
  const Model<Scalar> model(d);
  Data<Scalar> data(model);
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_vector(2, 3.0, rng), v = random_vector(2, 2.0, rng);
    const double th = q(1), xd = v(0), thd = v(1), F = 0.5 * k - 4.0;
    Eigen::Matrix2d M;
    M << m0 + m, m * c * std::cos(th), m * c * std::cos(th), J + m * c * c;
    const Eigen::Vector2d h(-m * c * std::sin(th) * thd * thd + d0 * xd, -m * g * c * std::sin(th) + d1 * thd);
    const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
    const Eigen::Vector2d r(F - h(0), -h(1));
    const Eigen::Vector2d qdd((M(1, 1) * r(0) - M(0, 1) * r(1)) / det, (M(0, 0) * r(1) - M(1, 0) * r(0)) / det);
    const double tol = tolerance<Scalar>() * 10;
    IPEND_CHECK_CLOSE(crba(model, data, as<Scalar>(q)), M, tol, tol);
    IPEND_CHECK_CLOSE(bias_forces(model, data, as<Scalar>(q), as<Scalar>(v)), h, tol, tol);
    IPEND_CHECK_CLOSE(forward_dynamics(model, data, as<Scalar>(q), as<Scalar>(v), Scalar(F)), qdd, tol, tol);
    CHECK(close(value_of(kinetic_energy(model, data, as<Scalar>(q), as<Scalar>(v))),
                0.5 * (m0 + m) * xd * xd + m * c * xd * thd * std::cos(th) + 0.5 * (J + m * c * c) * thd * thd,
                tol, tol));
    CHECK(close(value_of(potential_energy(model, data, as<Scalar>(q))), m * g * c * std::cos(th), tol, tol));
  }
}
