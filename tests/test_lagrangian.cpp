// SPDX-License-Identifier: MIT
// M(q) is the Hessian of the kinetic energy in v, and h(q, v) is what the Euler–Lagrange equation
// leaves at q̈ = 0, both from the independent Lagrangian of lagrangian.hpp (autodiff for first
// derivatives, a central difference for the one mixed derivative ∂²T/∂v∂q · v).
#include "lagrangian.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

using VecAD = Eigen::Matrix<AD, Eigen::Dynamic, 1>;

/// Seeds x as the autodiff variables.
VecAD seeded(const Eigen::VectorXd& x) {
  VecAD r(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) r(i) = AD(x(i), x.size(), i);
  return r;
}

/// ∂T/∂v, ∂(T − V)/∂q and ∂D/∂v at (q, v).
struct Partials {
  Eigen::VectorXd dT_dv, dL_dq, dD_dv;
};

Partials partials(const Description& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const Lagrangian<AD> lag{d};
  Partials p;
  AD T, V;
  lag.energies(q, seeded(v), T, V);
  p.dT_dv = T.derivatives();
  p.dD_dv = lag.dissipation(q, seeded(v)).derivatives();
  lag.energies(seeded(q), v, T, V);
  p.dL_dq = (T - V).derivatives();
  return p;
}

std::vector<Description> variants() {
  std::vector<Description> all;
  for (int n : {1, 2, 3, 7}) {
    Description d = chain(n, 5 + n);
    d.links.back().weight.shape = Shape::sphere;
    d.links.back().weight.mass = 0.2;
    d.links.back().weight.radius = 0.05;
    d.links.front().weight.shape = Shape::cylinder;
    d.links.front().weight.mass = 0.1;
    d.links.front().weight.radius = 0.04;
    d.links.front().weight.height = 0.1;
    d.links.front().weight.axis = Axis::along;
    d.links.front().weight.position = 0.1;
    all.push_back(d);
    d.frame = {Reference::bottom, Direction::ccw};
    d.angles = Angles::relative;
    d.friction = Friction::absolute;
    all.push_back(d);
  }
  return all;
}

}  // namespace

TEST_CASE("M(q) equals the Hessian of the kinetic energy in v") {
  std::mt19937 rng(21);
  double worst_seen = 0;
  for (const Description& d : variants()) {
    const Model<double> model(d);
    Data<double> data(model);
    const int nv = model.nv();
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_vector(nv, 3.0, rng);
      Eigen::MatrixXd H(nv, nv);
      for (int j = 0; j < nv; ++j) H.col(j) = partials(d, q, Eigen::VectorXd::Unit(nv, j)).dT_dv;
      const Eigen::MatrixXd M = crba(model, data, q);
      worst_seen = std::max(worst_seen, (M - H).cwiseAbs().maxCoeff() / H.cwiseAbs().maxCoeff());
      IPEND_CHECK_CLOSE(M, H, 1e-13, 1e-12);
    }
  }
  MESSAGE("largest |M − ∂²T/∂v²| / max|M|: " << worst_seen);
}

TEST_CASE("h(q v) equals the Euler–Lagrange terms of the Lagrangian and Rayleigh function") {
  std::mt19937 rng(22);
  double worst_seen = 0;
  const double eps = 1e-5;
  for (const Description& d : variants()) {
    const Model<double> model(d);
    Data<double> data(model);
    const int nv = model.nv();
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_vector(nv, 3.0, rng), v = random_vector(nv, 2.0, rng);
      const Partials p = partials(d, q, v);
      // d/dt ∂T/∂v at q̈ = 0 is (∂²T/∂v∂q) v: a central difference of ∂T/∂v along v.
      const Eigen::VectorXd dpdt =
          (partials(d, q + eps * v, v).dT_dv - partials(d, q - eps * v, v).dT_dv) / (2 * eps);
      const Eigen::VectorXd expected = dpdt - p.dL_dq + p.dD_dv;
      const Eigen::VectorXd h = bias_forces(model, data, q, v);
      worst_seen = std::max(worst_seen, (h - expected).cwiseAbs().maxCoeff() / expected.cwiseAbs().maxCoeff());
      IPEND_CHECK_CLOSE(h, expected, 1e-8, 1e-8);
    }
  }
  MESSAGE("largest |h − Euler–Lagrange| / max|h|: " << worst_seen);
}

TEST_CASE("kinetic and potential energy equal the independent Lagrangian's") {
  std::mt19937 rng(23);
  for (const Description& d : variants()) {
    const Model<double> model(d);
    Data<double> data(model);
    const Lagrangian<double> lag{d};
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_vector(model.nv(), 3.0, rng), v = random_vector(model.nv(), 2.0, rng);
      double T, V;
      lag.energies(q, v, T, V);
      CHECK(close(kinetic_energy(model, data, q, v), T, 1e-13, 1e-12));
      CHECK(close(potential_energy(model, data, q), V, 1e-13, 1e-12));
      CHECK(close(0.5 * v.dot(crba(model, data, q) * v), T, 1e-13, 1e-12));
    }
  }
}
