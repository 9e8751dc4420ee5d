// SPDX-License-Identifier: MIT
// Autodiff through the library with seeded derivatives: ∂q̈/∂(q, v, u) by AutoDiffScalar against
// central finite differences of the double-precision forward dynamics, and ∂T/∂v = M v.
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE("seeded autodiff through forward dynamics matches finite differences") {
  std::mt19937 rng(81);
  for (Input input : {Input::force, Input::acceleration})
    for (bool simplified : {false, true})
      for (Angles angles : {Angles::absolute, Angles::relative}) {
        Description d = chain(3, 81);
        d.input = input;
        d.simplified = simplified;
        d.angles = angles;
        d.friction = angles == Angles::relative ? Friction::absolute : Friction::relative;
        d.frame = {Reference::right, Direction::ccw};
        const Model<double> model(d);
        Data<double> data(model);
        const Model<AD> admodel = model.cast<AD>();
        Data<AD> addata(admodel);
        const int nv = model.nv(), nz = 2 * nv + 1;
        const Eigen::VectorXd q = random_vector(nv, 3.0, rng), v = random_vector(nv, 2.0, rng);
        const double u = 0.7;
        Eigen::Matrix<AD, Eigen::Dynamic, 1> qs(nv), vs(nv);
        for (int i = 0; i < nv; ++i) {
          qs(i) = AD(q(i), nz, i);
          vs(i) = AD(v(i), nz, nv + i);
        }
        const AD us(u, nz, 2 * nv);
        const Eigen::Matrix<AD, Eigen::Dynamic, 1> qdd = forward_dynamics(admodel, addata, qs, vs, us);
        Eigen::MatrixXd J(nv, nz);
        for (int i = 0; i < nv; ++i) J.row(i) = qdd(i).derivatives().transpose();
        Eigen::MatrixXd Jfd(nv, nz);
        const double eps = 1e-6;
        for (int j = 0; j < nz; ++j) {
          Eigen::VectorXd z(nz);
          z << q, v, u;
          Eigen::VectorXd zp = z, zm = z;
          zp(j) += eps;
          zm(j) -= eps;
          const Eigen::VectorXd fp = forward_dynamics(model, data, zp.head(nv), zp.segment(nv, nv), zp(2 * nv));
          const Eigen::VectorXd fm = forward_dynamics(model, data, zm.head(nv), zm.segment(nv, nv), zm(2 * nv));
          Jfd.col(j) = (fp - fm) / (2 * eps);
        }
        INFO("input " << to_string(input) << ", simplified " << simplified << ", angles " << to_string(angles));
        IPEND_CHECK_CLOSE(J, Jfd, 1e-6, 1e-6);
        const Eigen::VectorXd plain = forward_dynamics(model, data, q, v, u);
        for (int i = 0; i < nv; ++i) CHECK(close(qdd(i).value(), plain(i), 1e-13, 1e-13));
      }
}

TEST_CASE("autodiff of the kinetic energy in v gives M v") {
  const Model<double> model(chain(5, 82));
  Data<double> data(model);
  const Model<AD> admodel = model.cast<AD>();
  Data<AD> addata(admodel);
  std::mt19937 rng(82);
  const Eigen::VectorXd q = random_vector(6, 3.0, rng), v = random_vector(6, 2.0, rng);
  // Every input carries a derivative vector of the same size (zeros for q, held constant).
  Eigen::Matrix<AD, Eigen::Dynamic, 1> qs(6), vs(6);
  for (int i = 0; i < 6; ++i) {
    qs(i) = AD(q(i), Eigen::VectorXd::Zero(6));
    vs(i) = AD(v(i), 6, i);
  }
  const AD T = kinetic_energy(admodel, addata, qs, vs);
  IPEND_CHECK_CLOSE(T.derivatives(), crba(model, data, q) * v, 1e-13, 1e-12);
}
