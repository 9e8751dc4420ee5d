// SPDX-License-Identifier: MIT
// Riccati, Lyapunov, LQR, controllability and observability against closed forms derived by
// hand below, Riccati residuals, closed-loop stability, and the continuous limit of the
// discrete design (two different algorithms: Hamiltonian Schur vs. doubling).
#include <ipend/control/lqr.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/io/json.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {
Eigen::MatrixXd mat(int r, int c, std::initializer_list<double> v) {
  Eigen::MatrixXd m(r, c);
  auto it = v.begin();
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = *it++;
  return m;
}
Eigen::MatrixXd scalar(double x) { return Eigen::MatrixXd::Constant(1, 1, x); }

// The Riccati equations, recomputed here from their definitions (not the library's
// care_residual/dare_residual): ‖residual‖_F over the sum of its terms' norms. The DARE's terms
// nearly cancel (AᵀXA ≈ X for a short sample time): 1e-10 there, 1e-12 for the CARE.
double care_residual_here(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                          const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd AtX = A.transpose() * X, XGX = X * B * R.inverse() * B.transpose() * X;
  return (AtX + AtX.transpose() - XGX + Q).norm() / (2 * AtX.norm() + XGX.norm() + Q.norm());
}
double dare_residual_here(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                          const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd AtXA = A.transpose() * X * A, AtXB = A.transpose() * X * B;
  const Eigen::MatrixXd S = R + B.transpose() * X * B;
  const Eigen::MatrixXd cross = AtXB * S.inverse() * AtXB.transpose();
  return (AtXA - X - cross + Q).norm() / (AtXA.norm() + X.norm() + cross.norm() + Q.norm());
}
// Largest real part and largest modulus of the eigenvalues of A − B K, by Eigen directly.
double max_real_eigenvalue(const Eigen::MatrixXd& Acl) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues().real().maxCoeff();
}
double spectral_radius(const Eigen::MatrixXd& Acl) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues().cwiseAbs().maxCoeff();
}
}  // namespace

TEST_CASE("care/lqr: scalar closed form 2aX − b²X²/r + q = 0") {
  // Positive root X = r(a + sqrt(a² + b²q/r))/b², K = bX/r, closed loop a − bK = −sqrt(a² + b²q/r).
  for (const double a : {-2.0, 0.0, 1.5}) {
    const double b = 0.7, q = 3.0, r = 0.4;
    const double root = std::sqrt(a * a + b * b * q / r);
    const Lqr<double> l = lqr(scalar(a), scalar(b), scalar(q), scalar(r));
    CHECK(l.X(0, 0) == doctest::Approx(r * (a + root) / (b * b)).epsilon(1e-13));
    CHECK(l.K(0, 0) == doctest::Approx((a + root) / b).epsilon(1e-13));
    CHECK(l.closed_loop_eigenvalues(0).real() == doctest::Approx(-root).epsilon(1e-13));
    CHECK(l.residual < 1e-14);
  }
}

TEST_CASE("care/lqr: double integrator closed form") {
  // A = [0 1; 0 0], B = [0; 1], Q = diag(q1, q2), R = r. Entrywise the CARE reads
  // (1,1): q1 − X12²/r = 0, (2,2): 2X12 + q2 − X22²/r = 0, (1,2): X11 − X12X22/r = 0.
  const double q1 = 4.0, q2 = 0.5, r = 0.25;
  const double X12 = std::sqrt(q1 * r), X22 = std::sqrt(r * (q2 + 2 * X12)), X11 = X12 * X22 / r;
  const Lqr<double> l =
      lqr(mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(2, 2, {q1, 0, 0, q2}), scalar(r));
  IPEND_CHECK_CLOSE(l.X, mat(2, 2, {X11, X12, X12, X22}), 1e-13, 1e-13);
  IPEND_CHECK_CLOSE(l.K, mat(1, 2, {X12 / r, X22 / r}), 1e-13, 1e-13);
  CHECK(l.closed_loop_eigenvalues(0).real() < 0);
}

TEST_CASE("dare/dlqr: scalar closed form b²X² − ((a²−1)r + qb²)X − qr = 0") {
  for (const double a : {0.5, 1.0, 1.8}) {
    const double b = 0.3, q = 2.0, r = 0.7;
    const double p = (a * a - 1) * r + q * b * b;
    const double X = (p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
    const Lqr<double> l = dlqr(scalar(a), scalar(b), scalar(q), scalar(r));
    CHECK(l.X(0, 0) == doctest::Approx(X).epsilon(1e-12));
    CHECK(l.K(0, 0) == doctest::Approx(b * X * a / (r + b * b * X)).epsilon(1e-12));
    CHECK(std::abs(l.closed_loop_eigenvalues(0)) < 1);
    CHECK(l.residual < 1e-14);
  }
}

TEST_CASE("lqr/dlqr on pendulums: small residual - stable closed loop - discrete → continuous") {
  for (int n = 1; n <= 4; ++n) {
    const Model<double> model(chain(n, 30 + static_cast<unsigned>(n)));
    for (const std::string at : {"upright", "downward"}) {
      INFO("n = " << n << " at " << at);
      const Linearization<double> lin = linearize(model, equilibrium(model, at).q);
      const int nz = 2 * model.nv();
      Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(nz, nz);
      Q(0, 0) = 10;
      const Eigen::MatrixXd R = scalar(0.1);
      const Lqr<double> c = lqr(lin.A, lin.B, Q, R);
      CHECK(c.residual < 1e-12);
      CHECK(care_residual_here(lin.A, lin.B, Q, R, c.X) < 1e-12);
      IPEND_CHECK_CLOSE(c.K, Eigen::MatrixXd(R.inverse() * lin.B.transpose() * c.X), 1e-12, 1e-10);
      CHECK(c.closed_loop_eigenvalues(0).real() < 0);
      CHECK(max_real_eigenvalue(lin.A - lin.B * c.K) < 0);
      // A's column 0 is zero (nothing depends on x), so the CARE's (0,0) entry reads
      // Q00 − (BᵀX)_0²/R = 0: |K_x| = sqrt(Q00/R) = 10.
      CHECK(std::abs(c.K(0, 0)) == doctest::Approx(10.0).epsilon(1e-10));
      CHECK((c.X - c.X.transpose()).norm() == 0.0);
      CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(c.X).eigenvalues().minCoeff() > 0);
      const double T = 1e-4;
      const DiscreteSystem<double> s = c2d(lin, T);
      const Eigen::MatrixXd QT = Q * T, RT = R * T;
      const Lqr<double> d = dlqr(s.A, s.B, QT, RT);
      CHECK(d.residual < 1e-12);
      CHECK(dare_residual_here(s.A, s.B, QT, RT, d.X) < 1e-10);
      const Eigen::MatrixXd S = RT + s.B.transpose() * d.X * s.B;
      IPEND_CHECK_CLOSE(d.K, Eigen::MatrixXd(S.inverse() * s.B.transpose() * d.X * s.A), 1e-12,
                        1e-9);
      CHECK(d.closed_loop_eigenvalues.cwiseAbs().maxCoeff() < 1);
      CHECK(spectral_radius(s.A - s.B * d.K) < 1);
      CHECK((d.X - d.X.transpose()).norm() == 0.0);
      // Σ (xᵀQx + uᵀRu) T → ∫, so the discrete gain tends to the continuous one, error O(T).
      IPEND_CHECK_CLOSE(d.K, c.K, 1e-3, 1e-2);
      const DiscreteSystem<double> s2 = c2d(lin, 0.02);
      const Lqr<double> d2 = dlqr(s2.A, s2.B, Q, R);
      CHECK(d2.residual < 1e-12);
      CHECK(dare_residual_here(s2.A, s2.B, Q, R, d2.X) < 1e-10);
      CHECK(d2.closed_loop_eigenvalues.cwiseAbs().maxCoeff() < 1);
      CHECK(spectral_radius(s2.A - s2.B * d2.K) < 1);
    }
  }
}

TEST_CASE("lqr: the upright 5-link chain with strongly unstable modes") {
  const Model<double> model(chain(5, 3));
  const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
  const Lqr<double> l =
      lqr(lin.A, lin.B, Eigen::MatrixXd(Eigen::MatrixXd::Identity(12, 12)), scalar(1));
  CHECK(l.residual < 1e-10);
  CHECK(l.closed_loop_eigenvalues(0).real() < 0);
}

TEST_CASE("lyapunov: closed forms and residual") {
  // Scalar: 2aX + c = 0 → X = −c/(2a).
  CHECK(lyapunov(scalar(-2.0), scalar(3.0))(0, 0) == doctest::Approx(0.75).epsilon(1e-14));
  const Eigen::MatrixXd A = mat(3, 3, {-1, 2, 0, -3, -1, 1, 0.5, 0, -2});
  const Eigen::MatrixXd C = mat(3, 3, {2, 1, 0, 1, 3, 0.5, 0, 0.5, 1});
  const Eigen::MatrixXd X = lyapunov(A, C);
  CHECK((A.transpose() * X + X * A + C).norm() < 1e-13);
  CHECK_THROWS_AS(
      lyapunov(mat(2, 2, {0, 1, -1, 0}), Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2))),
      InvalidArgument);
}

TEST_CASE("controllability and observability: hand examples and the pendulum") {
  SUBCASE("two identical decoupled modes driven by one input: rank 1") {
    const RankTest<double> r = controllability(mat(2, 2, {-1, 0, 0, -1}), mat(2, 1, {1, 1}));
    CHECK(r.rank == 1);
    CHECK_FALSE(r.full);
    CHECK(r.mode_margins.maxCoeff() < 1e-12);  // [A + I, B] has rank 1 for both λ = −1
    CHECK(r.singular_values(1) < 1e-12);
  }
  SUBCASE("chain of integrators: controllable, Krylov matrix = identity") {
    const RankTest<double> r =
        controllability(mat(3, 3, {0, 1, 0, 0, 0, 1, 0, 0, 0}), mat(3, 1, {0, 0, 1}));
    CHECK(r.rank == 3);
    CHECK(r.full);
    IPEND_CHECK_CLOSE(r.singular_values, Eigen::Vector3d(1, 1, 1), 1e-14, 1e-14);
  }
  SUBCASE("pendulum: controllable at upright; x unobservable from angles only") {
    const Model<double> model(chain(2, 5));
    const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
    const RankTest<double> c = controllability(lin.A, lin.B);
    CHECK(c.full);
    CHECK(c.rank == 6);
    CHECK(c.mode_margins.minCoeff() > 1e-6);
    const OutputMatrices<double> angles = output_matrices(model, {1, 2});
    const RankTest<double> o = observability(lin.A, angles.C);
    // Nothing depends on x, so x is invisible; ẋ is seen through the cart friction δ0 ẋ.
    CHECK(o.rank == 5);
    CHECK(o.mode_margins.minCoeff() < 1e-12);
    const RankTest<double> ox = observability(lin.A, output_matrices(model, {0, 1, 2}).C);
    CHECK(ox.full);
  }
  SUBCASE("frictionless pendulum: neither x nor ẋ seen by the angles") {
    Description d = chain(2, 5);
    d.cart.damping = 0;
    const Model<double> model(d);
    const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
    CHECK(observability(lin.A, output_matrices(model, {1, 2}).C).rank == 4);
    CHECK(observability(lin.A, output_matrices(model, {0}).C).full);
  }
}

TEST_CASE("riccati: no stabilizing solution and bad input are errors naming the argument") {
  // Unstabilizable: the mode λ = 1 is not reached by B.
  CHECK_THROWS_AS(care(mat(2, 2, {1, 0, 0, 2}), mat(2, 1, {0, 1}),
                       Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2)), scalar(1)),
                  InvalidArgument);
  CHECK_THROWS_AS(dare(mat(2, 2, {1.5, 0, 0, 0.5}), mat(2, 1, {0, 1}),
                       Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2)), scalar(1)),
                  InvalidArgument);
  // The pendulum's cart position not weighted: λ = 0 is undetectable, no stabilizing solution.
  const Model<double> model(chain(1));
  const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4);
  Q(0, 0) = 0;
  CHECK_THROWS_AS(lqr(lin.A, lin.B, Q, scalar(1)), InvalidArgument);
  const DiscreteSystem<double> s = c2d(lin, 0.01);
  CHECK_THROWS_AS(dlqr(s.A, s.B, Q, scalar(1)), InvalidArgument);
  Description frictionless;
  frictionless.cart.mass = 0.5;
  frictionless.links = {rod(0.2, 0.5)};
  const Model<double> fm(frictionless);
  const Linearization<double> fl = linearize(fm, equilibrium(fm, "upright").q);
  CHECK_THROWS_AS(lqr(fl.A, fl.B, Q, scalar(1)), InvalidArgument);
  CHECK_THROWS_AS(dlqr(c2d(fl, 0.01).A, c2d(fl, 0.01).B, Q, scalar(1)), InvalidArgument);
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2, 2);
  CHECK_THROWS_WITH_AS(lqr(I2, mat(2, 1, {0, 1}), mat(2, 2, {1, 0, 0, -1}), scalar(1)),
                       "Q: must be symmetric positive semidefinite, smallest eigenvalue -1",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(lqr(I2, mat(2, 1, {0, 1}), I2, scalar(0)),
                       "R: must be symmetric positive definite, smallest eigenvalue 0",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(lqr(I2, mat(2, 1, {0, 1}), mat(2, 2, {1, 1, 0, 1}), scalar(1)),
                       "Q: must be symmetric", InvalidArgument);
  CHECK_THROWS_WITH_AS(lqr(I2, mat(3, 1, {0, 1, 0}), I2, scalar(1)), "B: expected 2 rows, got 3x1",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(lqr(I2, mat(2, 1, {0, std::nan("")}), I2, scalar(1)),
                       "B(1,0): must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(controllability(I2, mat(2, 1, {0, 1}), 0.0), "tol: must be in (0, 1), got 0",
                       InvalidArgument);
}

TEST_CASE("poles are the eigenvalues sorted by real part then imaginary part - descending") {
  // ±2i: equal real parts, sorted by imaginary part.
  const VectorXc<double> p = poles(mat(2, 2, {0, 1, -4, 0}));
  CHECK(std::abs(p(0) - std::complex<double>(0, 2)) < 1e-14);
  CHECK(std::abs(p(1) - std::complex<double>(0, -2)) < 1e-14);
  // Block upper triangular, eigenvalues in the order −1, −2 ± 5i, 3, 0.5 down the diagonal, then
  // mixed by a similarity transform: sorted, 3, 0.5, −1, −2 + 5i, −2 − 5i.
  const Eigen::MatrixXd D = mat(5, 5, {-1, 1,  0,  2, 1,  //
                                       0,  -2, 5,  1, 0,  //
                                       0,  -5, -2, 0, 1,  //
                                       0,  0,  0,  3, 1,  //
                                       0,  0,  0,  0, 0.5});
  const Eigen::MatrixXd S = mat(5, 5, {2, 1, 0, 0, 1,  //
                                       0, 1, 1, 0, 0,  //
                                       1, 0, 3, 1, 0,  //
                                       0, 1, 0, 2, 1,  //
                                       0, 0, 1, 0, 1});
  const VectorXc<double> q = poles(Eigen::MatrixXd(S * D * S.inverse()));
  const std::complex<double> expected[] = {{3, 0}, {0.5, 0}, {-1, 0}, {-2, 5}, {-2, -5}};
  REQUIRE(q.size() == 5);
  for (int i = 0; i < 5; ++i) {
    CAPTURE(i);
    CHECK(std::abs(q(i) - expected[i]) < 1e-12);
  }
}

TEST_CASE("docs/CONTROL.md example: upright double.json - expressions as arguments") {
  const Model<double> model(
      load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json"));
  const Equilibrium<double> up = equilibrium(model, "upright");
  const Linearization<double> lin = linearize(model, up.q);
  CHECK(controllability(lin.A, lin.B).full);
  Eigen::VectorXd qd(6);
  qd << 10, 100, 100, 1, 1, 1;
  const Lqr<double> k = lqr(lin.A, lin.B, qd.asDiagonal(), Eigen::MatrixXd::Constant(1, 1, 0.1));
  CHECK(k.residual < 1e-12);
  CHECK(std::abs(k.K(0, 0)) == doctest::Approx(10.0).epsilon(1e-10));  // √(Q00/R)
  const DiscreteSystem<double> d = c2d(lin, 0.01);
  const Lqr<double> kd = dlqr(d.A, d.B, qd.asDiagonal(), Eigen::MatrixXd::Constant(1, 1, 0.1));
  CHECK(kd.closed_loop_eigenvalues.cwiseAbs().maxCoeff() < 1);
}
