// SPDX-License-Identifier: MIT
// The composite-rigid-body M(q) against a second algorithm: its columns rebuilt from inverse
// dynamics (RNEA), Q(q, 0, e_j) − Q(q, 0, 0) = M e_j; symmetry and positive definiteness; the
// forward/inverse dynamics round trip; compile-time and run-time link counts agree.
#include <Eigen/Eigenvalues>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE_TEMPLATE("CRBA equals M rebuilt column by column from RNEA", Scalar, IPEND_SCALARS) {
  std::mt19937 rng(31);
  for (int n : {1, 2, 3, 10, 40}) {
    Description d = chain(n, n);
    d.angles = n % 2 ? Angles::absolute : Angles::relative;
    d.frame = {n % 3 ? Reference::top : Reference::left, n % 2 ? Direction::cw : Direction::ccw};
    const Model<Scalar> model(d);
    Data<Scalar> data(model);
    const int nv = model.nv();
    const Eigen::VectorXd q = random_vector(nv, 3.0, rng);
    using VectorS = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
    const VectorS zero = VectorS::Zero(nv);
    const VectorS g = rnea(model, data, as<Scalar>(q), zero, zero);
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> H(nv, nv);
    for (int j = 0; j < nv; ++j) H.col(j) = rnea(model, data, as<Scalar>(q), zero, VectorS(VectorS::Unit(nv, j))) - g;
    const double tol = std::is_same_v<Scalar, float> ? 2e-3 : 1e-11;
    IPEND_CHECK_CLOSE(crba(model, data, as<Scalar>(q)), H, tol, tol);
  }
}

TEST_CASE("M is symmetric positive definite at random states - n = 1 … 100") {
  std::mt19937 rng(32);
  for (int n : {1, 2, 5, 20, 100}) {
    const Model<double> model(chain(n, 100 + n));
    Data<double> data(model);
    for (int k = 0; k < 5; ++k) {
      const Eigen::MatrixXd M = crba(model, data, random_vector(model.nv(), 3.14, rng));
      CHECK((M - M.transpose()).cwiseAbs().maxCoeff() == 0.0);
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
      CHECK(eig.eigenvalues().minCoeff() > 0.0);
    }
  }
}

TEST_CASE("forward then inverse dynamics returns the applied force - n = 1 … 100") {
  std::mt19937 rng(33);
  double worst_seen = 0;
  for (int n : {1, 2, 3, 10, 50, 100}) {
    const Model<double> model(chain(n, 200 + n));
    Data<double> data(model);
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_vector(model.nv(), 3.14, rng), v = random_vector(model.nv(), 1.0, rng);
      const double F = 3.0 * (k - 2);
      const Eigen::VectorXd qdd = forward_dynamics(model, data, q, v, F);
      const Eigen::VectorXd Q = rnea(model, data, q, v, qdd);
      const Eigen::VectorXd expected = Eigen::VectorXd::Unit(model.nv(), 0) * F;
      const double scale = bias_forces(model, data, q, v).cwiseAbs().maxCoeff() + std::abs(F);
      worst_seen = std::max(worst_seen, (Q - expected).cwiseAbs().maxCoeff() / scale);
      IPEND_CHECK_CLOSE(Q, expected, 1e-10 * scale, 0.0);
    }
  }
  MESSAGE("largest |rnea(fd(F)) − F| / (|h| + |F|): " << worst_seen);
}

template <int N>
void compare_fixed_and_dynamic(std::mt19937& rng) {
  const Description d = chain(N, 300 + N);
  const Model<double, N> fixed(d);
  Data<double, N> fdata(fixed);
  const Model<double> dynamic(d);
  Data<double> ddata(dynamic);
  const Eigen::Matrix<double, N + 1, 1> q = random_vector(N + 1, 3.0, rng), v = random_vector(N + 1, 1.0, rng);
  CHECK(crba(fixed, fdata, q) == crba(dynamic, ddata, Eigen::VectorXd(q)));
  CHECK(bias_forces(fixed, fdata, q, v) == bias_forces(dynamic, ddata, Eigen::VectorXd(q), Eigen::VectorXd(v)));
  IPEND_CHECK_CLOSE(forward_dynamics(fixed, fdata, q, v, 0.7),
                    forward_dynamics(dynamic, ddata, Eigen::VectorXd(q), Eigen::VectorXd(v), 0.7), 1e-13, 1e-13);
}

TEST_CASE("compile-time link count gives the run-time results") {
  std::mt19937 rng(34);
  compare_fixed_and_dynamic<1>(rng);
  compare_fixed_and_dynamic<2>(rng);
  compare_fixed_and_dynamic<3>(rng);
  compare_fixed_and_dynamic<5>(rng);
}
