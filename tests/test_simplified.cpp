// SPDX-License-Identifier: MIT
// The simplified model and the acceleration input (docs/MODEL.md §5).
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE_TEMPLATE("simplified model: the cart ignores the links - the link rows are unchanged", Scalar,
                   IPEND_SCALARS) {
  Description complete = chain(3, 71);
  for (LinkSpec& l : complete.links) l.damping = 0.0;
  complete.cart.damping = 0.0;
  Description simplified = chain(3, 71);  // with friction: the simplified model drops it
  simplified.simplified = true;
  const Model<Scalar> a(complete), b(simplified);
  Data<Scalar> da(a), db(b);
  const double total = [&] {
    double m = complete.cart.mass;
    for (const LinkSpec& l : complete.links) m += l.mass;
    return m;
  }();
  std::mt19937 rng(71);
  const double tol = tolerance<Scalar>() * 10;
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_vector(4, 3.0, rng), v = random_vector(4, 2.0, rng);
    const double F = k - 4.5;
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> qdd = forward_dynamics(b, db, as<Scalar>(q), as<Scalar>(v), Scalar(F));
    CHECK(close(value_of(qdd(0)), F / total, tol, tol));
    // The link rows of the complete, frictionless model hold with the simplified accelerations.
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> Q = rnea(a, da, as<Scalar>(q), as<Scalar>(v), qdd);
    IPEND_CHECK_CLOSE(Q.tail(3), Eigen::Vector3d::Zero(), tol, 0.0);
    // Its own M and h: row 0 is (total, 0, 0, 0) and h_0 = 0.
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> M = crba(b, db, as<Scalar>(q));
    CHECK(close(value_of(M(0, 0)), total, tol, tol));
    CHECK(value_of(M.row(0).tail(3).cwiseAbs().sum()) == 0.0);
    CHECK(value_of(bias_forces(b, db, as<Scalar>(q), as<Scalar>(v))(0)) == 0.0);
    IPEND_CHECK_CLOSE(M.bottomRows(3), crba(a, da, as<Scalar>(q)).bottomRows(3), tol, tol);
    // and M q̈ + h = Q holds for the simplified equations too.
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> lhs = M * qdd + bias_forces(b, db, as<Scalar>(q), as<Scalar>(v));
    IPEND_CHECK_CLOSE(lhs, (Eigen::Vector4d() << F, 0, 0, 0).finished(), tol, tol);
  }
}

TEST_CASE("acceleration input: ẍ = u - link rows solved and the implied force drives the force model") {
  Description force = chain(3, 72), accel = force;
  accel.input = Input::acceleration;
  const Model<double> a(force), b(accel);
  Data<double> da(a), db(b);
  std::mt19937 rng(72);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_vector(4, 3.0, rng), v = random_vector(4, 2.0, rng);
    const double u = 0.8 * k - 3;
    const Eigen::VectorXd qdd = forward_dynamics(b, db, q, v, u);
    CHECK(qdd(0) == u);
    const double F = db.force;
    // The force model pushed with the implied force moves exactly like the servo-driven cart.
    IPEND_CHECK_CLOSE(forward_dynamics(a, da, q, v, F), qdd, 1e-12, 1e-12);
    // and that force is the cart row of inverse dynamics.
    CHECK(close(rnea(a, da, q, v, qdd)(0), F, 1e-12, 1e-12));
  }
}

TEST_CASE("simplified model with acceleration input: ẍ = u and frictionless link rows") {
  Description d = chain(2, 73);
  d.simplified = true;
  d.input = Input::acceleration;
  Description frictionless = chain(2, 73);
  frictionless.cart.damping = 0;
  for (LinkSpec& l : frictionless.links) l.damping = 0;
  frictionless.input = Input::acceleration;
  const Model<double> a(d), b(frictionless);
  Data<double> da(a), db(b);
  const Eigen::Vector3d q(0.1, 0.5, -1.0), v(0.3, -0.2, 0.9);
  const Eigen::VectorXd qdd = forward_dynamics(a, da, q, v, 2.0);
  CHECK(qdd(0) == 2.0);
  IPEND_CHECK_CLOSE(qdd, forward_dynamics(b, db, q, v, 2.0), 1e-14, 1e-14);
  CHECK(close(da.force, 2.0 * a.total_mass(), 1e-14, 1e-14));
}
