// SPDX-License-Identifier: MIT
// Linearization against independent references: central finite differences of the forward
// dynamics, autodiff straight through the forward dynamics (a second algorithm), the single
// cart-pole's closed form derived by hand below, Bogdanov's double pendulum (docs/MODEL.md §8)
// linearized by hand, frame transforms, and the zero-order hold against closed forms.
#include <algorithm>
#include <complex>
#include <ipend/control/equilibria.hpp>
#include <ipend/control/linearize.hpp>
#include <limits>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// Central differences of ż = (v, q̈(q, v, u)) in z and u, step h.
void finite_differences(const Model<double>& model, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& v, double u, Eigen::MatrixXd& A,
                        Eigen::MatrixXd& B) {
  const int nv = model.nv(), nz = 2 * nv;
  Data<double> data(model);
  auto zdot = [&](const Eigen::VectorXd& z, double uu) {
    Eigen::VectorXd out(nz);
    out.head(nv) = z.tail(nv);
    out.tail(nv) = forward_dynamics(model, data, z.head(nv), z.tail(nv), uu);
    return out;
  };
  Eigen::VectorXd z(nz);
  z << q, v;
  A.resize(nz, nz);
  const double h = 1e-6;
  for (int j = 0; j < nz; ++j) {
    Eigen::VectorXd zp = z, zm = z;
    zp(j) += h;
    zm(j) -= h;
    A.col(j) = (zdot(zp, u) - zdot(zm, u)) / (2 * h);
  }
  B = (zdot(z, u + h) - zdot(z, u - h)) / (2 * h);
}

std::vector<Description> variants() {
  std::vector<Description> all;
  for (int k = 0; k < 6; ++k) {
    Description d = chain(3, 11 + k);
    d.links[2].weight.shape = Shape::sphere;
    d.links[2].weight.mass = 0.1;
    d.links[2].weight.radius = 0.04;
    d.frame = all_frames()[static_cast<std::size_t>(k + 1)];
    if (k == 1) d.simplified = true;
    if (k == 2) d.input = Input::acceleration;
    if (k == 3) d.angles = Angles::relative;
    if (k == 4) d.friction = Friction::absolute;
    if (k == 5) {
      d.simplified = true;
      d.input = Input::acceleration;
    }
    all.push_back(d);
  }
  return all;
}

std::vector<std::complex<double>> sorted(const Eigen::VectorXcd& l) {
  std::vector<std::complex<double>> s(l.data(), l.data() + l.size());
  std::sort(s.begin(), s.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return s;
}

}  // namespace

TEST_CASE("linearize: A and B match central finite differences of the forward dynamics") {
  std::mt19937 rng(3);
  for (const Description& d : variants()) {
    const Model<double> model(d);
    for (int k = 0; k < 3; ++k) {
      const Eigen::VectorXd q = random_vector(4, 2.0, rng), v = random_vector(4, 1.5, rng);
      const double u = 0.7 * k - 0.5;
      const Linearization<double> lin = linearize(model, q, v, u);
      Eigen::MatrixXd A, B;
      finite_differences(model, q, v, u, A, B);
      INFO("simplified " << d.simplified << " input " << std::string(to_string(d.input))
                         << " angles " << std::string(to_string(d.angles)));
      IPEND_CHECK_CLOSE(lin.A, A, 1e-6, 1e-6);
      IPEND_CHECK_CLOSE(lin.B, B, 1e-6, 1e-6);
      Data<double> data(model);
      IPEND_CHECK_CLOSE(lin.f.tail(4), forward_dynamics(model, data, q, v, u), 1e-12, 1e-12);
      IPEND_CHECK_CLOSE(lin.f.head(4), v, 1e-300, 0.0);
    }
  }
}

TEST_CASE("linearize: equals autodiff straight through CRBA + Cholesky forward dynamics") {
  using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  std::mt19937 rng(5);
  for (const Description& d : variants()) {
    const Model<double> model(d);
    const Model<AD> admodel = model.cast<AD>();
    Data<AD> addata(admodel);
    const Eigen::VectorXd q = random_vector(4, 2.0, rng), v = random_vector(4, 1.5, rng);
    const double u = 0.3;
    Eigen::Matrix<AD, Eigen::Dynamic, 1> qa(4), va(4);
    for (int i = 0; i < 4; ++i) {
      qa(i) = AD(q(i), 9, i);
      va(i) = AD(v(i), 9, 4 + i);
    }
    const AD ua(u, 9, 8);
    const Eigen::Matrix<AD, Eigen::Dynamic, 1> qdd = forward_dynamics(admodel, addata, qa, va, ua);
    Eigen::MatrixXd J(4, 9);
    for (int i = 0; i < 4; ++i) J.row(i) = qdd(i).derivatives().transpose();
    const Linearization<double> lin = linearize(model, q, v, u);
    IPEND_CHECK_CLOSE(lin.A.bottomRows(4), J.leftCols(8), 1e-10, 1e-10);
    IPEND_CHECK_CLOSE(lin.B.bottomRows(4), J.col(8), 1e-10, 1e-10);
  }
}

TEST_CASE("linearize: single cart-pole with friction matches the closed form - up and down") {
  // Cart m0, δ0; rod m, L, c = L/2, J = mL²/12, joint friction δ1; top/cw, θ from up, cw.
  // T = ½(m0+m)ẋ² + m c cosθ ẋθ̇ + ½(J + mc²)θ̇², V = m g c cosθ, so
  //   (m0+m)ẍ + mc cosθ θ̈ − mc sinθ θ̇² + δ0ẋ = F,   mc cosθ ẍ + (J+mc²)θ̈ − mgc sinθ + δ1θ̇ = 0.
  // At θ* with k = cosθ* = ±1, v = 0: [Mt k·mc; k·mc Io][ẍ; θ̈] = [F − δ0ẋ; k·mgc(θ−θ*) − δ1θ̇],
  // Mt = m0+m, Io = J + mc², Δ = Mt·Io − (mc)²; invert the 2×2 by hand.
  const double m0 = 0.5, d0 = 0.5, m = 0.2, L = 0.5, d1 = 0.005, g = 9.81;
  const double c = L / 2, J = m * L * L / 12, Mt = m0 + m, Io = J + m * c * c;
  const double Dl = Mt * Io - m * c * m * c;
  Description d;
  d.cart = {m0, d0};
  d.links = {rod(m, L, d1)};
  const Model<double> model(d);
  for (const double k : {1.0, -1.0}) {
    Eigen::Vector2d q(0.3, k > 0 ? 0.0 : EIGEN_PI);
    const Linearization<double> lin = linearize(model, q);
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    A(0, 2) = A(1, 3) = 1;
    A(2, 1) = -m * c * k * m * g * c * k / Dl;  // −(k mc)(k mgc)/Δ
    A(2, 2) = -Io * d0 / Dl;
    A(2, 3) = k * m * c * d1 / Dl;
    A(3, 1) = Mt * k * m * g * c / Dl;
    A(3, 2) = k * m * c * d0 / Dl;
    A(3, 3) = -Mt * d1 / Dl;
    const Eigen::Vector4d B(0, 0, Io / Dl, -k * m * c / Dl);
    IPEND_CHECK_CLOSE(lin.A, A, 1e-12, 1e-12);
    IPEND_CHECK_CLOSE(lin.B, B, 1e-12, 1e-12);
  }
  SUBCASE("simplified model: ẍ = F/Mt, Io θ̈ = k·mgc(θ−θ*) − k·mc ẍ (no friction)") {
    d.simplified = true;
    const Model<double> simple(d);
    for (const double k : {1.0, -1.0}) {
      const Linearization<double> lin =
          linearize(simple, Eigen::Vector2d(0.0, k > 0 ? 0.0 : EIGEN_PI));
      Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
      A(0, 2) = A(1, 3) = 1;
      A(3, 1) = k * m * g * c / Io;
      const Eigen::Vector4d B(0, 0, 1 / Mt, -k * m * c / (Io * Mt));
      IPEND_CHECK_CLOSE(lin.A, A, 1e-12, 1e-12);
      IPEND_CHECK_CLOSE(lin.B, B, 1e-12, 1e-12);
    }
  }
  SUBCASE("acceleration input: ẍ = u, Io θ̈ = k·mgc(θ−θ*) − δ1θ̇ − k·mc u") {
    d.input = Input::acceleration;
    const Model<double> servo(d);
    for (const double k : {1.0, -1.0}) {
      const Linearization<double> lin =
          linearize(servo, Eigen::Vector2d(0.0, k > 0 ? 0.0 : EIGEN_PI));
      Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
      A(0, 2) = A(1, 3) = 1;
      A(3, 1) = k * m * g * c / Io;
      A(3, 3) = -d1 / Io;
      const Eigen::Vector4d B(0, 0, 1, -k * m * c / Io);
      IPEND_CHECK_CLOSE(lin.A, A, 1e-12, 1e-12);
      IPEND_CHECK_CLOSE(lin.B, B, 1e-12, 1e-12);
    }
  }
}

TEST_CASE("linearize: Bogdanov's upright double pendulum - eigenvalues from his matrices by hand") {
  // M(0) q̈ = −∂G/∂q q with G = (0, −a1 sinθ1, −a2 sinθ2): K = diag(0, a1, a2). Eliminating ẍ
  // with the cart row (d1ẍ + d2θ̈1 + d3θ̈2 = 0) leaves Mr θ̈ = diag(a1, a2) θ, Mr = [d4 − d2²/d1,
  // d5 − d2d3/d1; ·, d6 − d3²/d1]; λ² = μ solves det(Mr) μ² − (a1 Mr22 + a2 Mr11) μ + a1a2 = 0.
  const double m0 = 1.5, m1 = 0.5, m2 = 0.75, L1 = 0.5, L2 = 0.75, g = 9.81;
  const double d1 = m0 + m1 + m2, d2 = (m1 / 2 + m2) * L1, d3 = m2 * L2 / 2,
               d4 = (m1 / 3 + m2) * L1 * L1, d5 = m2 * L1 * L2 / 2, d6 = m2 * L2 * L2 / 3;
  const double a1 = (m1 / 2 + m2) * L1 * g, a2 = m2 * L2 * g / 2;
  const double r11 = d4 - d2 * d2 / d1, r12 = d5 - d2 * d3 / d1, r22 = d6 - d3 * d3 / d1;
  const double qa = r11 * r22 - r12 * r12, qb = -(a1 * r22 + a2 * r11), qc = a1 * a2;
  const double disc = std::sqrt(qb * qb - 4 * qa * qc);
  const double mu_hi = (-qb + disc) / (2 * qa), mu_lo = (-qb - disc) / (2 * qa);
  REQUIRE(mu_lo > 0);
  const Model<double> model(bogdanov());
  const Equilibrium<double> up = equilibrium(model, "upright");
  REQUIRE(up.eigenvalues.size() == 6);
  CHECK(up.unstable_modes == 2);
  IPEND_CHECK_CLOSE(Eigen::Vector2d(up.eigenvalues(0).real(), up.eigenvalues(1).real()),
                    Eigen::Vector2d(std::sqrt(mu_hi), std::sqrt(mu_lo)), 1e-9, 1e-9);
  IPEND_CHECK_CLOSE(Eigen::Vector2d(up.eigenvalues(4).real(), up.eigenvalues(5).real()),
                    Eigen::Vector2d(-std::sqrt(mu_lo), -std::sqrt(mu_hi)), 1e-9, 1e-9);
  for (int i = 0; i < 6; ++i) CHECK(std::abs(up.eigenvalues(i).imag()) < 1e-9);
  CHECK(std::abs(up.eigenvalues(2)) < 1e-6);  // the cart: a double zero
  CHECK(std::abs(up.eigenvalues(3)) < 1e-6);
}

TEST_CASE("linearize: eigenvalues are frame-independent and A and B map by the frame transform") {
  // θ' = s's θ + const for absolute angles (docs/MODEL.md §2): z' = P z + c, P = diag(1, s's·I, 1,
  // s's·I), so A' = P A P⁻¹ and B' = P B. Relative angles: θ_rel = S θ_abs with S the
  // differencing matrix (θ_1, θ_2 − θ_1, …) times s.
  const Description base = chain(3, 4);
  const Model<double> ref(base);
  Data<double> data(ref);
  std::mt19937 rng(9);
  const Eigen::VectorXd q = random_vector(4, 1.0, rng), v = random_vector(4, 1.0, rng);
  const Linearization<double> lin = linearize(ref, q, v, 0.4);
  absolute_angles(ref, data, q);
  const Eigen::VectorXd phi = data.phi;
  for (const Frame& f : all_frames())
    for (const Angles angles : {Angles::absolute, Angles::relative}) {
      Description d = base;
      d.frame = f;
      d.angles = angles;
      const Model<double> model(d);
      const double s = f.direction == Direction::cw ? 1 : -1;
      const double phi_ref = EIGEN_PI / 2 * quarter_turns(f.reference);
      // Position map q' = S q + c from reference (top/cw absolute, θ = φ) coordinates.
      Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
      S(0, 0) = 1;
      for (int i = 1; i <= 3; ++i) {
        S(i, i) = s;
        if (angles == Angles::relative && i >= 2) S(i, i - 1) = -s;
      }
      Eigen::VectorXd q2(4);
      q2(0) = q(0);
      for (int i = 1; i <= 3; ++i)
        q2(i) = s * (phi(i - 1) - (angles == Angles::relative && i >= 2 ? phi(i - 2) : phi_ref));
      const Eigen::VectorXd v2 = S * v;
      Eigen::MatrixXd P = Eigen::MatrixXd::Zero(8, 8);
      P.topLeftCorner(4, 4) = S;
      P.bottomRightCorner(4, 4) = S;
      const Linearization<double> lin2 = linearize(model, q2, v2, 0.4);
      INFO("frame " << name(f) << " " << to_string(angles));
      IPEND_CHECK_CLOSE(lin2.A, P * lin.A * P.inverse(), 1e-10, 1e-10);
      IPEND_CHECK_CLOSE(lin2.B, P * lin.B, 1e-10, 1e-10);
      const std::vector<std::complex<double>> e1 =
          sorted(Eigen::EigenSolver<Eigen::MatrixXd>(lin.A).eigenvalues());
      const std::vector<std::complex<double>> e2 =
          sorted(Eigen::EigenSolver<Eigen::MatrixXd>(lin2.A).eigenvalues());
      for (std::size_t i = 0; i < e1.size(); ++i) CHECK(std::abs(e1[i] - e2[i]) < 1e-8);
      // Equilibria: the same physical upright state in every frame has the same eigenvalues.
      const Equilibrium<double> u1 = equilibrium(ref, "upright"),
                                u2 = equilibrium(model, "upright");
      for (Eigen::Index i = 0; i < u1.eigenvalues.size(); ++i)
        CHECK(std::abs(u1.eigenvalues(i) - u2.eigenvalues(i)) < 1e-7);
    }
}

TEST_CASE("linearize: fixed-size models and long double agree with the dynamic double version") {
  const Description d = chain(2, 8);
  std::mt19937 rng(2);
  const Eigen::VectorXd q = random_vector(3, 1.0, rng), v = random_vector(3, 1.0, rng);
  const Linearization<double> ref = linearize(Model<double>(d), q, v, 0.2);
  const Linearization<double> fixed = linearize(Model<double, 2>(d), q, v, 0.2);
  IPEND_CHECK_CLOSE(fixed.A, ref.A, 1e-13, 1e-13);
  IPEND_CHECK_CLOSE(fixed.B, ref.B, 1e-13, 1e-13);
  const Linearization<long double> ld =
      linearize(Model<long double>(d), as<long double>(q), as<long double>(v), 0.2L);
  IPEND_CHECK_CLOSE(ld.A, ref.A, 1e-12, 1e-12);
}

TEST_CASE("linearize: bad input names the argument") {
  const Model<double> model(chain(2));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(3), v = Eigen::VectorXd::Zero(3);
  q(1) = std::nan("");
  CHECK_THROWS_WITH_AS(linearize(model, q, v, 0.0), "q[1]: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(linearize(model, Eigen::VectorXd::Zero(2)), "q: expected 3 entries, got 2",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(
      linearize(model, Eigen::VectorXd::Zero(3), v, std::numeric_limits<double>::infinity()),
      "u: must be finite, got inf", InvalidArgument);
}

TEST_CASE("output matrices select the measured state entries") {
  const Model<double> model(chain(2));
  const OutputMatrices<double> o = output_matrices(model, {0, 1, 2});
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 6);
  C(0, 0) = C(1, 1) = C(2, 2) = 1;
  CHECK(o.C == C);
  CHECK(o.D == Eigen::MatrixXd::Zero(3, 1));
  CHECK(measured_positions(model) == std::vector<int>{0, 1, 2});
  CHECK_THROWS_WITH_AS(output_matrices(model, {0, 7}), "measured[1]: must be in [0, 5], got 7",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(output_matrices(model, {2, 2}), "measured[1]: repeats state index 2",
                       InvalidArgument);
  CHECK_THROWS_AS(output_matrices(model, {}), InvalidArgument);
}

TEST_CASE("c2d: zero-order hold against closed forms and the semigroup property") {
  SUBCASE("scalar: Ad = e^{aT}, Bd = b (e^{aT} − 1)/a") {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Constant(1, 1, -1.3),
                          B = Eigen::MatrixXd::Constant(1, 1, 2.0);
    const DiscreteSystem<double> s = c2d(A, B, 0.25);
    CHECK(s.A(0, 0) == doctest::Approx(std::exp(-1.3 * 0.25)).epsilon(1e-14));
    CHECK(s.B(0, 0) == doctest::Approx(2.0 * (std::exp(-1.3 * 0.25) - 1) / -1.3).epsilon(1e-13));
  }
  SUBCASE("double integrator: Ad = [1 T; 0 1], Bd = [T²/2; T]") {
    Eigen::MatrixXd A(2, 2), B(2, 1);
    A << 0, 1, 0, 0;
    B << 0, 1;
    const double T = 0.1;
    const DiscreteSystem<double> s = c2d(A, B, T);
    Eigen::MatrixXd Ad(2, 2), Bd(2, 1);
    Ad << 1, T, 0, 1;
    Bd << T * T / 2, T;
    IPEND_CHECK_CLOSE(s.A, Ad, 1e-15, 1e-14);
    IPEND_CHECK_CLOSE(s.B, Bd, 1e-15, 1e-14);
  }
  SUBCASE("pendulum: two steps of T are one step of 2T") {
    const Model<double> model(bogdanov());
    const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
    const DiscreteSystem<double> s1 = c2d(lin, 0.01), s2 = c2d(lin, 0.02);
    IPEND_CHECK_CLOSE(s2.A, s1.A * s1.A, 1e-12, 1e-11);
    IPEND_CHECK_CLOSE(s2.B, s1.A * s1.B + s1.B, 1e-12, 1e-11);
  }
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2), B = Eigen::MatrixXd::Ones(2, 1);
  CHECK_THROWS_WITH_AS(c2d(A, B, 0.0), "dt: must be > 0, got 0", InvalidArgument);
  CHECK_THROWS_WITH_AS(c2d(A, Eigen::MatrixXd(Eigen::MatrixXd::Ones(3, 1)), 0.1),
                       "B: expected 2 rows, got 3", InvalidArgument);
}
