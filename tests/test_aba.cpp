// SPDX-License-Identifier: MIT
// The articulated-body algorithm against the independent CRBA + RNEA + Cholesky path, for every
// model option and every benchmarked n, at random states.
//
// Agreement is checked three ways, because M(q) of a long chain is ill-conditioned (cond(M)
// reaches 1e9 at n = 1000 for random states), so no two double-precision algorithms can agree
// to 1e-12 in the forward sense there:
//  - forward: ‖q̈_aba − q̈_crba‖ ≤ 1e-12 ‖q̈‖ where M is well conditioned (n ≤ 20);
//  - backward, every n up to 1000: q̈_aba satisfies CRBA's M q̈ + h = (F, 0, …, 0) to
//    1e-12 (‖M‖‖q̈‖ + ‖h‖ + |F|);
//  - forward against CRBA + Cholesky in long double (n ≤ 200): ‖q̈_aba − q̈_ref‖ ≤ 1e-12 ‖q̈_ref‖.
#include <Eigen/LU>
#include <ipend/algorithm/aba.hpp>
#include <ipend/core/trig.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// The six model variants ABA must support: every frame is covered by cycling through them.
Description variant(int n, int option, int k) {
  Description d = chain(n, static_cast<unsigned>(7 * n + option));
  const std::vector<Frame> frames = all_frames();
  d.frame = frames[static_cast<std::size_t>(k + option) % frames.size()];
  switch (option) {
    case 1: d.angles = Angles::relative; break;
    case 2: d.friction = Friction::absolute; break;
    case 3: d.angles = Angles::relative; d.friction = Friction::absolute; break;
    case 4: d.input = Input::acceleration; break;
    case 5: d.simplified = true; break;
    case 6: d.input = Input::acceleration; d.angles = Angles::relative; d.friction = Friction::absolute; break;
    default: break;
  }
  if (n >= 2) {
    d.links[static_cast<std::size_t>(n / 2)].weight.shape = Shape::sphere;
    d.links[static_cast<std::size_t>(n / 2)].weight.mass = 0.1;
    d.links[static_cast<std::size_t>(n / 2)].weight.radius = 0.03;
  }
  return d;
}

constexpr int kOptions = 7;
const char* const kOptionNames[kOptions] = {"absolute angles, relative friction",
                                            "relative angles",
                                            "absolute friction",
                                            "relative angles, absolute friction",
                                            "acceleration input",
                                            "simplified",
                                            "acceleration input, relative angles, absolute friction"};

double relative_error(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / b.norm();
}

}  // namespace

TEST_CASE("aba: forward agreement with CRBA + Cholesky to 1e-12 (n <= 20 and every option)") {
  std::mt19937 rng(11);
  for (int n : {1, 2, 3, 5, 10, 20})
    for (int option = 0; option < kOptions; ++option)
      for (int k = 0; k < 4; ++k) {
        const Model<double> model(variant(n, option, k));
        Data<double> da(model), dc(model);
        const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
        const double u = random_vector(1, 5.0, rng)(0);
        const Eigen::VectorXd a = aba(model, da, q, v, u);
        const Eigen::VectorXd c = forward_dynamics_crba(model, dc, q, v, u);
        INFO("n = " << n << ", " << kOptionNames[option] << ", frame " << name(model.description().frame));
        CHECK(relative_error(a, c) <= 1e-12);
        CHECK(close(da.force, dc.force, 1e-12, 1e-12));
      }
}

TEST_CASE("aba: satisfies M q'' + h = (F 0 ... 0) of CRBA/RNEA to 1e-12 at every benchmarked n") {
  std::mt19937 rng(12);
  for (int n : {1, 2, 3, 5, 10, 20, 50, 100, 200, 500, 1000})
    for (int option = 0; option < kOptions; ++option) {
      const Model<double> model(variant(n, option, n));
      Data<double> da(model), dc(model);
      const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
      const double u = random_vector(1, 5.0, rng)(0);
      const Eigen::VectorXd a = aba(model, da, q, v, u);
      const Eigen::MatrixXd& M = crba(model, dc, q);
      const Eigen::VectorXd& h = bias_forces(model, dc, q, v);
      Eigen::VectorXd Q = Eigen::VectorXd::Zero(n + 1);
      Q(0) = da.force;
      const double scale = M.norm() * a.norm() + h.norm() + std::abs(da.force);
      INFO("n = " << n << ", " << kOptionNames[option]);
      CHECK((M * a + h - Q).norm() <= 1e-12 * scale);
      if (model.input() == Input::acceleration) CHECK(a(0) == u);
      if (model.input() == Input::force) CHECK(da.force == u);
    }
}

TEST_CASE("aba: forward error against CRBA + Cholesky in long double below 1e-12 (n <= 200)") {
  std::mt19937 rng(13);
  for (int n : {50, 100, 200})
    for (int option : {0, 3, 4}) {
      const Description d = variant(n, option, 0);
      const Model<double> model(d);
      const Model<long double> reference(d);
      Data<double> da(model);
      Data<long double> dr(reference);
      const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
      const Eigen::VectorXd a = aba(model, da, q, v, 1.5);
      const Eigen::VectorXd r =
          forward_dynamics_crba(reference, dr, as<long double>(q), as<long double>(v), 1.5L)
              .cast<double>();
      INFO("n = " << n << ", " << kOptionNames[option]);
      CHECK(relative_error(a, r) <= 1e-12);
    }
}

TEST_CASE_TEMPLATE("aba: every scalar type agrees with double CRBA + Cholesky", Scalar, IPEND_SCALARS) {
  std::mt19937 rng(14);
  for (int option = 0; option < kOptions; ++option) {
    const Description d = variant(4, option, option);
    const Model<double> reference(d);
    Data<double> dr(reference);
    const Model<Scalar> model(d);
    Data<Scalar> data(model);
    const Eigen::VectorXd q = random_vector(5, 3.0, rng), v = random_vector(5, 2.0, rng);
    const Eigen::VectorXd r = forward_dynamics_crba(reference, dr, q, v, 0.8);
    const auto& a = aba(model, data, as<Scalar>(q), as<Scalar>(v), Scalar(0.8));
    INFO(kOptionNames[option]);
    IPEND_CHECK_CLOSE(a, r, tolerance<Scalar>() * 10, tolerance<Scalar>() * 10);
    CHECK(close(value_of(data.force), dr.force, tolerance<Scalar>() * 10, tolerance<Scalar>() * 10));
  }
}

TEST_CASE("aba: autodiff derivative dq''/du equals the column of M^-1 (force input)") {
  // q̈ = M⁻¹ (u e_0 − h)  ⇒  ∂q̈/∂u = M⁻¹ e_0, from an independent dense solve.
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  std::mt19937 rng(15);
  const Description d = variant(6, 1, 2);
  const Model<AD1> model(d);
  Data<AD1> data(model);
  const Model<double> reference(d);
  Data<double> dr(reference);
  const Eigen::VectorXd q = random_vector(7, 3.0, rng), v = random_vector(7, 2.0, rng);
  const AD1 u(0.3, Eigen::Matrix<double, 1, 1>::Ones());
  const Eigen::Matrix<AD1, Eigen::Dynamic, 1>& a = aba(model, data, as<AD1>(q), as<AD1>(v), u);
  Eigen::VectorXd dadu(7), e0 = Eigen::VectorXd::Zero(7);
  for (int i = 0; i < 7; ++i) dadu(i) = a(i).derivatives()(0);
  e0(0) = 1.0;
  const Eigen::VectorXd expected = crba(reference, dr, q).partialPivLu().solve(e0);
  IPEND_CHECK_CLOSE(dadu, expected, 1e-12, 1e-10);
}

TEST_CASE("aba: compile-time link count gives the run-time result") {
  std::mt19937 rng(16);
  const Description d = variant(3, 3, 1);
  const Model<double> dynamic(d);
  const Model<double, 3> fixed(d);
  Data<double> dd(dynamic);
  Data<double, 3> df(fixed);
  const Eigen::Vector4d q = random_vector(4, 3.0, rng), v = random_vector(4, 2.0, rng);
  const Eigen::VectorXd a = aba(dynamic, dd, q, v, 0.4);
  const Eigen::Vector4d b = aba(fixed, df, q, v, 0.4);
  IPEND_CHECK_CLOSE(b, a, 1e-15, 1e-14);
}

TEST_CASE("aba: bad input throws naming the argument") {
  const Model<double> model(chain(2));
  Data<double> data(model);
  const Eigen::Vector3d q(0.0, 0.1, 0.2), v = Eigen::Vector3d::Zero();
  CHECK_THROWS_WITH_AS(aba(model, data, q, v, std::nan("")), "u: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(aba(model, data, Eigen::VectorXd::Zero(2), v, 0.0),
                       "q: expected 3 entries, got 2", InvalidArgument);
  const Eigen::Vector3d bad(0.0, INFINITY, 0.0);
  CHECK_THROWS_WITH_AS(aba(model, data, q, bad, 0.0), "v[1]: must be finite, got inf",
                       InvalidArgument);
}

TEST_CASE("sin_cos: the inline double kernel is within 2e-16 of long double sin and cos") {
  std::mt19937_64 rng(17);
  for (double range : {1.0, 4.0, 100.0, 1e4, 7.9e5}) {
    std::uniform_real_distribution<double> u(-range, range);
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double x = u(rng);
      double s = 0.0, c = 0.0;
      detail::sin_cos(x, s, c);
      const long double xl = x;
      worst = std::max({worst, static_cast<double>(std::fabs(s - std::sin(xl))),
                        static_cast<double>(std::fabs(c - std::cos(xl)))});
    }
    INFO("range " << range << ": worst " << worst);
    CHECK(worst <= 2e-16);
  }
  for (double x : {0.0, -0.0, 0.7853981633974483, 1.5707963267948966, -3.141592653589793, 1e6, -3e300}) {
    double s = 0.0, c = 0.0;
    detail::sin_cos(x, s, c);
    CHECK(std::abs(s - std::sin(x)) <= 2e-16);
    CHECK(std::abs(c - std::cos(x)) <= 2e-16);
  }
  double s = 0.0, c = 0.0;
  detail::sin_cos(std::nan(""), s, c);
  CHECK(std::isnan(s));
  CHECK(std::isnan(c));
  float sf = 0.0f, cf = 0.0f;
  detail::sin_cos(0.7f, sf, cf);
  CHECK(sf == static_cast<float>(std::sin(0.7)));
  CHECK(cf == static_cast<float>(std::cos(0.7)));
}

TEST_CASE("sin_cos: the two-lane array kernel gives the bits of the one-lane kernel") {
  // Odd and even counts, every quarter turn, and lanes that leave the fast range (|a| ≥ 8e5,
  // NaN) next to ones that do not.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  int compared = 0, differing = 0;
  for (int count : {1, 2, 3, 6, 7}) {
    for (int k : {-3, -1, 0, 1, 2, 3, 5}) {
      for (int trial = 0; trial < 200; ++trial) {
        double a[7], s[7], c[7];
        for (int i = 0; i < count; ++i) a[i] = u(rng);
        if (trial % 7 == 1) a[trial % count] = 9e5;
        if (trial % 11 == 2) a[trial % count] = std::nan("");
        detail::sin_cos_double_array(a, count, k, s, c);
        for (int i = 0; i < count; ++i) {
          double s1 = 0.0, c1 = 0.0;
          detail::sin_cos_quarter(a[i], k, s1, c1);
          const bool same = (std::isnan(s1) ? std::isnan(s[i]) : s[i] == s1) &&
                            (std::isnan(c1) ? std::isnan(c[i]) : c[i] == c1);
          ++compared;
          if (!same && differing++ == 0)
            MESSAGE("first difference: count " << count << ", k " << k << ", a[" << i
                                               << "] = " << a[i]);
        }
      }
    }
  }
  CHECK(compared == (1 + 2 + 3 + 6 + 7) * 7 * 200);
  CHECK(differing == 0);
  // The quarter turn itself: sin(a + π/2) = cos a, cos(a + π/2) = −sin a, exactly.
  const double a[2] = {0.3, -2.0};
  double s[2], c[2], s0[2], c0[2];
  detail::sin_cos_double_array(a, 2, 1, s, c);
  detail::sin_cos_double_array(a, 2, 0, s0, c0);
  for (int i = 0; i < 2; ++i) {
    CHECK(s[i] == c0[i]);
    CHECK(c[i] == -s0[i]);
  }
}
