// SPDX-License-Identifier: MIT
// The coordinate maps of model/coordinates.hpp against their definitions written out here: the
// joint angles ψ − ψ_ref = T q, the link angles φ = φ_ref + s E θ, T⁻¹ and the angle wrap.
#include <ipend/model/coordinates.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

TEST_CASE("coordinates: joint rates - their inverse and the link angles follow the definitions") {
  std::mt19937 rng(4);
  for (const Frame& frame : all_frames()) {
    for (Angles angles : {Angles::absolute, Angles::relative}) {
      Description d = chain(4, 2);
      d.frame = frame;
      d.angles = angles;
      const Model<double> model(d);
      Data<double> data(model);
      const double s = frame.direction == Direction::cw ? 1.0 : -1.0;
      const double ref = EIGEN_PI / 2 * model.quarter();
      const Eigen::VectorXd v = random_vector(5, 2.0, rng);
      // φ by definition, then ψ_i = φ_i − φ_{i−1} (ψ_1 = φ_1 − φ_ref): the relative angle of link i.
      Eigen::VectorXd phi(4), psi(5);
      double sum = 0;
      for (int i = 1; i <= 4; ++i) {
        sum += v(i);
        phi(i - 1) = ref + s * (angles == Angles::absolute ? v(i) : sum);
      }
      psi(0) = v(0);
      for (int i = 1; i <= 4; ++i) psi(i) = phi(i - 1) - (i == 1 ? ref : phi(i - 2));
      INFO(name(frame) << (angles == Angles::absolute ? " absolute" : " relative"));
      Eigen::VectorXd rates(5);
      to_joint_rates(model, v, rates);
      CHECK(worst(rates, psi, 1e-12, 1e-12) <= 1.0);
      from_joint_rates(model, rates);
      CHECK(worst(rates, v, 1e-12, 1e-12) <= 1.0);
      CHECK(worst(absolute_angles(model, data, v), phi, 1e-12, 1e-12) <= 1.0);
    }
  }
}

TEST_CASE("coordinates: wrap_angle maps every angle into the range above -pi up to pi") {
  const double pi = EIGEN_PI;
  for (double a : {-1e3, -7.0, -pi, -1.0, 0.0, 1.0, pi, 3.5, 10.0, 1e3}) {
    const double w = wrap_angle(a);
    INFO("a = " << a);
    CHECK(w > -pi);
    CHECK(w <= pi);
    CHECK(std::cos(w) == doctest::Approx(std::cos(a)).epsilon(1e-9));
    CHECK(std::sin(w) == doctest::Approx(std::sin(a)).epsilon(1e-9).scale(1));
  }
}
