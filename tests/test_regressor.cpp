// SPDX-License-Identifier: MIT
// The linear-in-parameters form Q = Y(q, v, q̈) p (algorithm/regressor.hpp) against the recursive
// Newton–Euler inverse dynamics: for every option combination, weight shape and Coulomb friction,
// Y p = rnea; and for one geometry, many random mass, CoG, inertia, weight and friction values
// whose p span all 4n + 3 directions share one Y, so that every column is checked, not only
// their sum.
#include <ipend/algorithm/regressor.hpp>
#include <ipend/algorithm/rnea.hpp>

#include <Eigen/LU>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// Random values of every parameter the regressor says enters only through p (masses, CoGs,
/// inertias, the weight's mass, friction); lengths, g, v_c and the options stay those of `d`.
Description regressor_variant(Description d, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.5, 1.5);
  d.cart.mass *= u(rng);
  d.cart.damping = 0.3 * u(rng);
  d.cart.coulomb = 0.5 * u(rng);
  for (LinkSpec& l : d.links) {
    l.mass *= u(rng);
    l.com = l.length * 0.5 * u(rng);
    l.inertia = l.mass * l.length * l.length / 12.0 * u(rng);
    l.damping = 0.02 * u(rng);
    l.coulomb = 0.03 * u(rng);
    if (l.weight.shape != Shape::none) l.weight.mass = 0.2 * u(rng);
  }
  return d;
}

}  // namespace

TEST_CASE_TEMPLATE("regressor: Y p equals rnea for every option", Scalar, IPEND_SCALARS) {
  std::mt19937 rng(81);
  int checked = 0;
  for (int n : {1, 2, 3, 5})
    for (int combo = 0; combo < kOptionCombos; ++combo) {
      if ((combo / 32) % 2 == 1) continue;  // the simplified model has no regressor form
      if (!std::is_same_v<Scalar, double> && combo % 8 != n % 8) continue;  // a sample for the others
      Description d = option_combination(n, combo, 300u + static_cast<unsigned>(combo), {});
      if (combo % 2) d = regressor_variant(d, rng);  // Coulomb friction on half of them
      const Model<Scalar> model(d);
      Data<Scalar> data(model);
      const int nv = model.nv();
      const VectorX<Scalar> q = random_vector<Scalar>(nv, 3.0, rng),
                            v = random_vector<Scalar>(nv, 1.0, rng),
                            a = random_vector<Scalar>(nv, 2.0, rng);
      MatrixX<Scalar> Y(nv, base_parameter_count(n));
      regressor(model, data, q, v, a, Y);
      const VectorX<Scalar> Q = rnea(model, data, q, v, a);
      const VectorX<Scalar> Yp = Y * base_parameters(model);
      INFO(describe_options(d));
      IPEND_CHECK_CLOSE(Yp, Q, 10 * tolerance<Scalar>(), 10 * tolerance<Scalar>());
      ++checked;
    }
  CHECK(checked > 0);
  if (std::is_same_v<Scalar, double>) CHECK(checked == 4 * 64);
}

TEST_CASE("regressor: every column - one Y for all parameter values of one geometry") {
  std::mt19937 rng(82);
  for (int n : {1, 2, 4})
    for (int combo : {0, 9, 22, 79}) {  // frames, angle and friction conventions, both inputs
      const Description base = option_combination(n, combo, 400u + static_cast<unsigned>(n), {});
      const int nv = n + 1, np = base_parameter_count(n);
      const Model<double> reference(base);
      Data<double> data(reference);
      const Eigen::VectorXd q = random_vector(nv, 3.0, rng), v = random_vector(nv, 1.0, rng),
                            a = random_vector(nv, 2.0, rng);
      Eigen::MatrixXd Y(nv, np);
      regressor(reference, data, q, v, a, Y);
      // np + 3 random parameter sets: their p must span every direction, and each must satisfy
      // rnea = Y p with the same Y.
      Eigen::MatrixXd P(np, np + 3);
      for (int k = 0; k < np + 3; ++k) {
        const Model<double> model(regressor_variant(base, rng));
        Data<double> model_data(model);
        P.col(k) = base_parameters(model);
        const Eigen::VectorXd Q = rnea(model, model_data, q, v, a);
        INFO(describe_options(base) << ", parameter set " << k);
        IPEND_CHECK_CLOSE(Eigen::VectorXd(Y * P.col(k)), Q, 1e-12, 1e-11);
      }
      Eigen::MatrixXd centred = P.rightCols(np + 2).colwise() - P.col(0);
      CHECK(Eigen::FullPivLU<Eigen::MatrixXd>(centred).rank() == np);
    }
}

TEST_CASE("regressor: bad arguments throw naming the argument") {
  Description d = bogdanov();
  const Model<double> model(d);
  Data<double> data(model);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(3);
  Eigen::MatrixXd Y(3, base_parameter_count(2)), wrong(3, 4);
  CHECK_THROWS_WITH_AS(regressor(model, data, z, z, z, wrong), doctest::Contains("Y: must be 3 x 11"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(regressor(model, data, Eigen::VectorXd::Zero(2), z, z, Y),
                       doctest::Contains("q"), InvalidArgument);
  Eigen::VectorXd bad = z;
  bad(1) = std::nan("");
  CHECK_THROWS_WITH_AS(regressor(model, data, z, bad, z, Y), doctest::Contains("v"), InvalidArgument);
  d.simplified = true;
  const Model<double> simplified(d);
  Data<double> sdata(simplified);
  CHECK_THROWS_WITH_AS(regressor(simplified, sdata, z, z, z, Y), doctest::Contains("simplified"),
                       InvalidArgument);
}
