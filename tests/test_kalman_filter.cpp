// SPDX-License-Identifier: MIT
// The Kalman filters, the sensor and the output-feedback loop (estimation/). Checked against the
// steady-state designs (dlqe's DARE, itself checked against Octave in test_kalman.cpp), a Monte
// Carlo run of the linear plant with Gaussian noise, finite differences of the RK4 step, the
// separation principle, and the plain sampled loop.
#include <ipend/control/lqg.hpp>
#include <ipend/estimation/kalman_filter.hpp>
#include <ipend/estimation/output_feedback.hpp>
#include <ipend/estimation/sensor.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "support.hpp"

namespace {

using namespace ipend;

/// The zero-order-hold model of the single pendulum at the upright, T = 0.01 s.
DiscreteSystem<double> upright_single(const Model<double>& model) {
  return c2d(linearize(model, Eigen::Vector2d(0.0, 0.0)), 0.01);
}

/// x and θ_1 measured: C of a 2n + 2 state.
Eigen::MatrixXd positions_c(int nz) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, nz);
  C(0, 0) = C(1, 1) = 1.0;
  return C;
}

/// A sample of N(0, S): L ξ with S = L Lᵀ (S > 0).
Eigen::VectorXd gaussian(const Eigen::MatrixXd& S, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd xi(S.rows());
  for (Eigen::Index i = 0; i < xi.size(); ++i) xi(i) = g(rng);
  return Eigen::MatrixXd(S.llt().matrixL()) * xi;
}

}  // namespace

TEST_CASE("kalman filter: the time-varying filter's covariance and gain converge to dlqe's") {
  const Model<double> model(test::chain(1));
  const DiscreteSystem<double> d = upright_single(model);
  const Eigen::MatrixXd C = positions_c(4);
  const Eigen::MatrixXd Q = Eigen::Vector4d(1e-8, 1e-8, 1e-6, 1e-4).asDiagonal();
  const Eigen::MatrixXd R = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  const Kalman<double> k = dlqe(d.A, C, Q, R);
  KalmanFilter f(d.A, d.B, C, Q, R, Eigen::VectorXd::Zero(4), 0.0);
  f.reset(Eigen::VectorXd::Zero(4), Eigen::MatrixXd::Identity(4, 4));
  for (int step = 0; step < 3000; ++step) {
    f.update(Eigen::Vector2d::Zero());
    if (step == 2999) {
      // After the update: Z and the gain M of the predicted P before it.
      CHECK((f.covariance() - k.Z).norm() <= 1e-9 * k.Z.norm());
      CHECK((f.gain() - k.gain).norm() <= 1e-9 * k.gain.norm());
    }
    f.predict(0.0);
  }
  CHECK((f.covariance() - k.P).norm() <= 1e-9 * k.P.norm());
}

TEST_CASE("kalman filter: Monte Carlo - the error covariance of the steady-state filter is dlqe's Z") {
  // LQG on the linear upright model with Gaussian process and measurement noise, 10^4 steps:
  // the estimation error e = z − ẑ (after each update) must have covariance Z. The error is
  // whitened (Z = L Lᵀ, w = L⁻¹ e, cov w = I); each entry of its sample covariance is compared
  // with I within 5 standard errors from 25 batch means (the errors are correlated in time).
  const Model<double> model(test::chain(1));
  const DiscreteSystem<double> d = upright_single(model);
  const Eigen::MatrixXd C = positions_c(4);
  const Eigen::MatrixXd Q = Eigen::Vector4d(1e-8, 1e-8, 1e-6, 1e-4).asDiagonal();
  const Eigen::MatrixXd R = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  Lqg g = lqg(d, C, Eigen::MatrixXd::Identity(4, 4), Eigen::MatrixXd::Identity(1, 1), Q, R,
              Eigen::VectorXd::Zero(4), 0.0);
  std::mt19937 rng(7);
  Eigen::VectorXd z = gaussian(g.estimator_design.P, rng);  // start error ~ N(0, P)
  const Eigen::MatrixXd Linv = Eigen::MatrixXd(g.estimator_design.Z.llt().matrixL()).inverse();
  const int steps = 10000, batches = 25, per = steps / batches;
  std::vector<Eigen::Matrix4d> batch(batches, Eigen::Matrix4d::Zero());
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd y = C * z + gaussian(R, rng);
    const double u = g.control(y);
    const Eigen::Vector4d w = Linv * (z - g.filter.estimate());
    batch[k / per] += w * w.transpose() / per;
    g.filter.predict(u);
    z = d.A * z + d.B * u + gaussian(Q, rng);
  }
  Eigen::Matrix4d mean = Eigen::Matrix4d::Zero();
  for (const Eigen::Matrix4d& b : batch) mean += b / batches;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j <= i; ++j) {
      double var = 0.0;
      for (const Eigen::Matrix4d& b : batch) var += (b(i, j) - mean(i, j)) * (b(i, j) - mean(i, j));
      const double se = std::sqrt(var / (batches - 1) / batches);
      INFO("whitened error covariance (" << i << "," << j << ") = " << mean(i, j) << " +- " << se);
      CHECK(std::abs(mean(i, j) - (i == j ? 1.0 : 0.0)) <= 5.0 * se);
      CHECK(se < 0.1);  // the comparison has teeth: 10 % or better
    }
}

TEST_CASE("kalman filter: LQG's loop has the eigenvalues of A - B K and A - A M C") {
  const Model<double> model(test::chain(2));
  const DiscreteSystem<double> d = c2d(linearize(model, Eigen::Vector3d::Zero()), 0.02);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 6);
  C(0, 0) = C(1, 1) = C(2, 2) = 1.0;
  const Eigen::MatrixXd Q = 1e-4 * Eigen::MatrixXd::Identity(6, 6), R = 1e-6 * Eigen::MatrixXd::Identity(3, 3);
  const Lqg g0 = lqg(d, C, Eigen::MatrixXd::Identity(6, 6), Eigen::MatrixXd::Identity(1, 1), Q, R,
                     Eigen::VectorXd::Zero(6), 0.0);
  // The loop (z, ẑ⁻) → (z⁺, ẑ⁺⁻) is linear without noise: its matrix column by column.
  Eigen::MatrixXd loop(12, 12);
  for (int c = 0; c < 12; ++c) {
    Lqg g = g0;
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(12, c);
    const Eigen::VectorXd z = e.head(6);
    g.filter.reset(e.tail(6), g.estimator_design.P);
    const double u = g.control(C * z);
    g.filter.predict(u);
    loop.col(c) << d.A * z + d.B * u, g.filter.estimate();
  }
  std::vector<std::complex<double>> got, expected;
  for (const auto& l : poles(loop)) got.push_back(l);
  for (const auto& l : g0.regulator.closed_loop_eigenvalues) expected.push_back(l);
  for (const auto& l : g0.estimator_design.estimator_eigenvalues) expected.push_back(l);
  const auto by_value = [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  };
  std::sort(got.begin(), got.end(), by_value);
  std::sort(expected.begin(), expected.end(), by_value);
  REQUIRE(got.size() == expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    INFO("eigenvalue " << i << ": loop " << got[i] << ", designs " << expected[i]);
    CHECK(std::abs(got[i] - expected[i]) <= 1e-8);
  }
}

TEST_CASE("kalman filter: the EKF's prediction is the RK4 step and F P F' + Q with F by finite differences") {
  const Model<double> model(test::chain(2));
  const int nz = 6;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, nz);
  C(0, 0) = C(1, 1) = C(2, 2) = 1.0;
  std::mt19937 rng(3);
  const Eigen::VectorXd z = test::random_vector(nz, 2.0, rng);
  const Eigen::MatrixXd G = Eigen::MatrixXd::Random(nz, nz);
  const Eigen::MatrixXd P0 = G * G.transpose(), Q = 1e-3 * Eigen::MatrixXd::Identity(nz, nz);
  const double T = 0.01, u = 1.5;
  ExtendedKalmanFilter<> ekf(model, T, C, Q, 1e-4 * Eigen::MatrixXd::Identity(3, 3), z, P0);
  ekf.predict(u);
  StepData<double> sd(model);
  const Eigen::VectorXd next = rk4_step(model, sd, z, u, T);
  CHECK((ekf.estimate() - next).norm() == 0.0);
  Eigen::MatrixXd F(nz, nz);
  const double h = 1e-6;
  for (int c = 0; c < nz; ++c) {
    const Eigen::VectorXd zp = z + h * Eigen::VectorXd::Unit(nz, c), zm = z - h * Eigen::VectorXd::Unit(nz, c);
    const Eigen::VectorXd fp = rk4_step(model, sd, zp, u, T);
    const Eigen::VectorXd fm = rk4_step(model, sd, zm, u, T);
    F.col(c) = (fp - fm) / (2 * h);
  }
  const Eigen::MatrixXd expected = F * P0 * F.transpose() + Q;
  CHECK((ekf.covariance() - expected).norm() <= 1e-7 * expected.norm());
}

TEST_CASE("kalman filter: the EKF tracks whole revolutions from quantized noisy encoders") {
  // The single pendulum driven through whole turns (the motion of a swing-up and beyond); x and
  // θ measured by encoders (0.02 mm, 4096 counts per revolution) with noise, no rates. The
  // EKF's errors stay at the sensor's level on the positions and are consistent with its own
  // covariance (mean normalized error squared below 2 n_z); a linear filter about the hanging
  // rest, on the same data, does not track the turns.
  const Model<double> model(test::chain(1));
  const double T = 0.01;
  SensorSpec spec;
  spec.measured = {0, 1};
  spec.noise = Eigen::Vector2d(2e-5, 5e-4);
  spec.counts_per_meter = 5e4;
  spec.counts_per_revolution = 4096;
  Sensor sensor(spec, 1);
  const Eigen::MatrixXd C = positions_c(4);
  const Eigen::MatrixXd Q = Eigen::Vector4d(1e-10, 1e-10, 1e-6, 1e-4).asDiagonal();
  const Eigen::MatrixXd R = sensor.error_variance().asDiagonal();
  const Eigen::Vector4d down(0.0, M_PI, 0.0, 0.0);
  ExtendedKalmanFilter<> ekf(model, T, C, Q, R, down, Q + C.transpose() * R * C);
  const DiscreteSystem<double> lin = c2d(linearize(model, Eigen::Vector2d(0.0, M_PI)), T);
  KalmanFilter kf(lin.A, lin.B, C, Q, R, down, 0.0);
  kf.reset(down, Q + C.transpose() * R * C);
  StepData<double> sd(model);
  Eigen::VectorXd z = down;
  double worst_angle = 0.0, worst_rate = 0.0, nees = 0.0, linear_worst = 0.0, turns = 0.0;
  const int steps = 800;
  for (int k = 0; k < steps; ++k) {
    const double t = k * T;
    // Energy pumping from the true state (u ∝ θ̇ cos θ, bounded), off after 5 s: whole turns.
    const double u = t < 5.0 ? std::clamp(-20.0 * z(3) * std::cos(z(1)), -25.0, 25.0) + (k < 5 ? 10.0 : 0.0) : 0.0;
    const Eigen::VectorXd& y = sensor.measure(z);
    const Eigen::VectorXd e = z - ekf.update(y);
    if (k > 20) {
      worst_angle = std::max(worst_angle, std::abs(e(1)));
      worst_rate = std::max(worst_rate, std::abs(e(3)));
      nees += e.dot(ekf.covariance().llt().solve(e)) / (steps - 21);
      linear_worst = std::max(linear_worst, std::abs(z(1) - kf.update(y)(1)));
    } else {
      kf.update(y);
    }
    ekf.predict(u);
    kf.predict(u);
    for (int s = 0; s < 10; ++s) z = rk4_step(model, sd, z, u, T / 10);
    turns = std::max(turns, std::abs(z(1) - M_PI) / (2 * M_PI));
  }
  MESSAGE("turns " << turns << ", worst angle error " << worst_angle << " rad, worst rate error "
                   << worst_rate << " rad/s, mean NEES " << nees << ", linear filter's worst angle error "
                   << linear_worst);
  CHECK(turns > 1.0);
  CHECK(worst_angle < 5.0 * std::sqrt(R(1, 1)));
  CHECK(worst_rate < 0.3);
  CHECK(nees < 8.0);
  CHECK(linear_worst > 10.0 * worst_angle);
}

TEST_CASE("sensor: noise and encoder counts have the stated statistics - rates are not quantized") {
  SensorSpec spec;
  spec.measured = {0, 1, 3};
  spec.noise = Eigen::Vector3d(1e-4, 2e-3, 0.05);
  spec.counts_per_meter = 1e4;
  spec.counts_per_revolution = 1024;
  spec.seed = 11;
  Sensor s(spec, 1);
  const double dx = 1e-4, dth = 2.0 * M_PI / 1024;
  CHECK(s.resolution()(0) == dx);
  CHECK(s.resolution()(1) == dth);
  CHECK(s.resolution()(2) == 0.0);
  std::mt19937 rng(2);
  const int n = 20000;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), var = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector4d z = test::random_vector(4, 1.0, rng);
    const Eigen::VectorXd& y = s.measure(z);
    CHECK(std::abs(y(0) / dx - std::round(y(0) / dx)) < 1e-6);
    CHECK(std::abs(y(1) / dth - std::round(y(1) / dth)) < 1e-6);
    const Eigen::Vector3d e(y(0) - z(0), y(1) - z(1), y(2) - z(3));
    mean += e / n;
    var += e.cwiseProduct(e) / n;
  }
  const Eigen::VectorXd expected = s.error_variance();
  CHECK(expected(0) == doctest::Approx(1e-8 + dx * dx / 12));
  for (int i = 0; i < 3; ++i) {
    // The variance of a sample variance is about 2 σ⁴ / n: 5 standard errors.
    INFO("output " << i << ": variance " << var(i) << ", expected " << expected(i));
    CHECK(std::abs(var(i) - expected(i)) <= 5.0 * std::sqrt(2.0 / n) * expected(i));
    CHECK(std::abs(mean(i)) <= 5.0 * std::sqrt(expected(i) / n));
  }
  // The same seed gives the same readings; another seed others.
  Sensor a(spec, 1), b(spec, 1);
  spec.seed = 12;
  Sensor c(spec, 1);
  const Eigen::Vector4d z(0.1, 0.2, 0.3, 0.4);
  const Eigen::VectorXd ya = a.measure(z);
  CHECK(ya == b.measure(z));
  CHECK(ya != c.measure(z));
}

TEST_CASE("output feedback: exact full-state sensing is the sampled loop - a delay of K samples shifts the input") {
  const Model<double> model(test::chain(1));
  const DiscreteSystem<double> d = upright_single(model);
  const Lqr<double> l = dlqr(d.A, d.B, Eigen::MatrixXd::Identity(4, 4), Eigen::MatrixXd::Identity(1, 1));
  const auto controller = [&](double, const StateRef& z) { return -(l.K * z)(0); };
  SimulationOptions so;
  so.t_end = 1.0;
  so.dt = 0.01;
  so.stepper = Stepper::rk4;
  const Eigen::Vector4d z0(0.0, 0.1, 0.0, 0.0);
  std::vector<double> plain, fed, late, late_commands;
  simulate_sampled(model, z0, controller, 0.01, so, [&](const Sample& s) { plain.push_back(s.force); });
  SensorSpec spec;
  spec.measured = {3, 2, 1, 0};  // every state, any order
  Sensor sensor(spec, 1);
  OutputFeedback loop;
  loop.sensor = &sensor;
  simulate_output_feedback(model, z0, controller, 0.01, loop, so,
                           [&](const Sample& s, const Eigen::VectorXd&, const Eigen::VectorXd&) { fed.push_back(s.force); });
  CHECK(fed == plain);
  // Delay 3: the input applied at t_k is the controller's output at t_{k-3}, 0 before.
  loop.delay = 3;
  const auto recorded = [&](double t, const StateRef& z) {
    const double u = controller(t, z);
    late_commands.push_back(u);
    return u;
  };
  simulate_output_feedback(model, z0, recorded, 0.01, loop, so,
                           [&](const Sample& s, const Eigen::VectorXd&, const Eigen::VectorXd&) { late.push_back(s.force); });
  REQUIRE(late.size() > 10);
  for (std::size_t k = 0; k + 1 < late.size(); ++k)
    CHECK(late[k] == (k < 3 ? 0.0 : late_commands[k - 3]));
}

TEST_CASE("output feedback: bad input names the argument") {
  const Model<double> model(test::chain(1));
  const Eigen::MatrixXd C = positions_c(4);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4), R = Eigen::MatrixXd::Identity(2, 2);
  SensorSpec spec;
  spec.measured = {0, 1};
  Sensor sensor(spec, 1);
  OutputFeedback loop;
  const auto controller = [](double, const StateRef&) { return 0.0; };
  SimulationOptions so;
  so.t_end = 0.1;
  const Eigen::Vector4d z0 = Eigen::Vector4d::Zero();
  const auto run = [&] { simulate_output_feedback(model, z0, controller, 0.01, loop, so, nullptr); };
  CHECK_THROWS_WITH_AS(run(), "sensor: the output-feedback loop needs one", InvalidArgument);
  loop.sensor = &sensor;
  CHECK_THROWS_WITH_AS(run(), doctest::Contains("estimator: x_dot is not measured"), InvalidArgument);
  loop.delay = -1;
  CHECK_THROWS_WITH_AS(run(), doctest::Contains("delay: must be >= 0"), InvalidArgument);
  loop.delay = 0;
  ExtendedKalmanFilter<> three(model, 0.01, Eigen::MatrixXd::Identity(3, 4), Q, Eigen::MatrixXd::Identity(3, 3), z0, Q);
  loop.estimator = &three;
  CHECK_THROWS_WITH_AS(run(), doctest::Contains("estimator: expects 3 measured outputs, the sensor gives 2"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(ExtendedKalmanFilter<>(model, 0.0, C, Q, R, z0, Q), doctest::Contains("T: must be > 0"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(ExtendedKalmanFilter<>(model, 0.01, C, Q, -R, z0, Q), doctest::Contains("R: must be symmetric positive definite"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(KalmanFilter(Q, Eigen::MatrixXd::Ones(3, 1), C, Q, R, z0, 0.0), doctest::Contains("B: expected 4x1"),
                       InvalidArgument);
  KalmanFilter f(Q, Eigen::MatrixXd::Ones(4, 1), C, Q, R, z0, 0.0);
  CHECK_THROWS_WITH_AS(f.update(Eigen::Vector3d::Zero()), doctest::Contains("y: expected 2 entries"), InvalidArgument);
  CHECK_THROWS_WITH_AS(f.predict(std::nan("")), doctest::Contains("u: must be finite"), InvalidArgument);
  spec.noise = Eigen::Vector2d(1.0, -1.0);
  CHECK_THROWS_WITH_AS(Sensor(spec, 1), doctest::Contains("noise: entry 1 must be >= 0"), InvalidArgument);
  spec.noise.resize(0);
  spec.counts_per_revolution = -3;
  CHECK_THROWS_WITH_AS(Sensor(spec, 1), doctest::Contains("counts_per_revolution: must be >= 0"), InvalidArgument);
  spec.counts_per_revolution = 0;
  spec.measured = {0, 4};
  CHECK_THROWS_WITH_AS(Sensor(spec, 1), doctest::Contains("measured[1]: must be in [0, 3]"), InvalidArgument);
  CHECK_THROWS_WITH_AS(state_indices(1, "x,theta2", "--measure"), doctest::Contains("--measure: 'theta2' is not a state"),
                       InvalidArgument);
  CHECK(state_indices(2, "theta2_dot,x", "m") == std::vector<int>{5, 0});
}
