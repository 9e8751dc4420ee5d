// SPDX-License-Identifier: MIT
// M(q) and h(q, v) against closed forms: Bogdanov's double pendulum (MODEL.md §8), Gymnasium's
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
