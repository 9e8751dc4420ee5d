// SPDX-License-Identifier: MIT
// Attached weights (docs/MODEL.md §3): zero mass is exactly no weight; a custom weight with a shape's
// inertia is that shape; a weight equals the same rigid body folded into the link by hand.
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE_TEMPLATE("a weight of zero mass gives exactly the model without it", Scalar, IPEND_SCALARS) {
  std::mt19937 rng(61);
  const Description bare = chain(3, 61);
  for (Shape shape : {Shape::point, Shape::sphere, Shape::cylinder, Shape::ring, Shape::custom}) {
    Description d = bare;
    WeightSpec& w = d.links[2].weight;
    w.shape = shape;
    w.mass = 0.0;
    w.radius = 0.05;
    w.height = 0.1;
    w.inner_radius = 0.01;
    w.outer_radius = 0.02;
    w.position = 0.1;
    const Model<Scalar> a(bare), b(d);
    Data<Scalar> da(a), db(b);
    const Eigen::VectorXd q = random_vector(4, 3.0, rng), v = random_vector(4, 2.0, rng);
    CHECK(crba(a, da, as<Scalar>(q)) == crba(b, db, as<Scalar>(q)));
    CHECK(bias_forces(a, da, as<Scalar>(q), as<Scalar>(v)) == bias_forces(b, db, as<Scalar>(q), as<Scalar>(v)));
    CHECK(forward_dynamics(a, da, as<Scalar>(q), as<Scalar>(v), Scalar(1)) ==
          forward_dynamics(b, db, as<Scalar>(q), as<Scalar>(v), Scalar(1)));
  }
}

TEST_CASE("a custom weight with the sphere's inertia equals the sphere") {
  Description sphere = chain(2, 62), custom = sphere;
  sphere.links[1].weight.shape = Shape::sphere;
  sphere.links[1].weight.mass = 0.25;
  sphere.links[1].weight.radius = 0.05;
  custom.links[1].weight.shape = Shape::custom;
  custom.links[1].weight.mass = 0.25;
  custom.links[1].weight.inertia = 2.0 / 5.0 * 0.25 * 0.05 * 0.05;
  const Model<double> a(sphere), b(custom);
  Data<double> da(a), db(b);
  std::mt19937 rng(62);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_vector(3, 3.0, rng), v = random_vector(3, 2.0, rng);
    IPEND_CHECK_CLOSE(crba(a, da, q), crba(b, db, q), 1e-15, 1e-15);
    IPEND_CHECK_CLOSE(forward_dynamics(a, da, q, v, 0.3), forward_dynamics(b, db, q, v, 0.3), 1e-14, 1e-14);
  }
}

TEST_CASE("a weight is the link with mass CoG and inertia combined by hand") {
  // Link m, L, c, J plus a ring of mass mw at position p: combined mass m + mw, CoG
  // (m c + mw p)/(m + mw), inertia about that CoG J + Jw + m (c − cg)² + mw (p − cg)² (Steiner).
  const double m = 0.75, L = 0.75, c = 0.375, J = m * L * L / 12, mw = 0.25, p = 0.6, r1 = 0.04, r2 = 0.06;
  const double Jw = 0.5 * mw * (r1 * r1 + r2 * r2);
  Description weighted = bogdanov(), folded = bogdanov();
  weighted.links[1].weight.shape = Shape::ring;
  weighted.links[1].weight.mass = mw;
  weighted.links[1].weight.position = p;
  weighted.links[1].weight.inner_radius = r1;
  weighted.links[1].weight.outer_radius = r2;
  const double cg = (m * c + mw * p) / (m + mw);
  folded.links[1].mass = m + mw;
  folded.links[1].com = cg;
  folded.links[1].inertia = J + Jw + m * (c - cg) * (c - cg) + mw * (p - cg) * (p - cg);
  const Model<double> a(weighted), b(folded);
  Data<double> da(a), db(b);
  std::mt19937 rng(63);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_vector(3, 3.0, rng), v = random_vector(3, 2.0, rng);
    IPEND_CHECK_CLOSE(crba(a, da, q), crba(b, db, q), 1e-14, 1e-13);
    IPEND_CHECK_CLOSE(bias_forces(a, da, q, v), bias_forces(b, db, q, v), 1e-13, 1e-13);
    CHECK(close(potential_energy(a, da, q), potential_energy(b, db, q), 1e-14, 1e-13));
  }
  positions(a, da, Eigen::Vector3d(0.2, 0.0, 0.0));
  CHECK(da.weights(1, 1) == doctest::Approx(0.5 + p));
  CHECK(std::isnan(da.weights(0, 0)));
}

TEST_CASE("weight inertia follows the shape table") {
  WeightSpec w;
  w.mass = 2.0;
  w.radius = 0.1;
  w.height = 0.3;
  w.inner_radius = 0.1;
  w.outer_radius = 0.2;
  w.inertia = 0.123;
  // Solid sphere ∫ r⊥² dm = 2/5 m r²; disc ½ m r²; rod-like cylinder about a diameter
  // m(3r² + h²)/12; annulus ½ m (r1² + r2²).
  w.shape = Shape::point;
  CHECK(weight_inertia(w) == 0.0);
  w.shape = Shape::sphere;
  CHECK(weight_inertia(w) == doctest::Approx(0.008));
  w.shape = Shape::cylinder;
  CHECK(weight_inertia(w) == doctest::Approx(0.01));
  w.axis = Axis::along;
  CHECK(weight_inertia(w) == doctest::Approx(2.0 * (0.03 + 0.09) / 12));
  w.shape = Shape::ring;
  CHECK(weight_inertia(w) == doctest::Approx(0.05));
  w.shape = Shape::custom;
  CHECK(weight_inertia(w) == 0.123);
}
