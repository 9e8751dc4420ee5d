// SPDX-License-Identifier: MIT
// The analytic derivatives of derivatives.hpp against two independent references:
//  - central finite differences in long double of forward_dynamics and rnea (step 1e-6
//    relative: truncation ~1e-13, rounding ~1e-13 of the derivative), compared to 1e-9 of
//    the matrix's scale;
//  - autodiff (Eigen::AutoDiffScalar<VectorXd>) straight through the textbook CRBA + RNEA +
//    Cholesky (forward_dynamics_crba) and through rnea, q, v (and u) seeded,
// for every option combination and weight shape, n = 1 … 12 and 50, at random states far from
// the equilibria; the other scalar types and compile-time link counts; argument checks.
#include <algorithm>
#include <ipend/algorithm/derivatives.hpp>
#include <limits>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

using LD = long double;
using VectorLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
using MatrixLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VectorAD = Eigen::Matrix<AD, Eigen::Dynamic, 1>;

/// The option combinations of this file (test::option_combination with its own seeds).
Description derivative_options(int n, int combo) {
  Description d = option_combination(n, combo, static_cast<unsigned>(2000 + 37 * n + combo),
                                     WeightPlacement{0.2, 0.7, 7});
  // A third of the combinations with Coulomb friction on every joint, v_c within the rates'
  // range (±2) so that the law's curvature shows.
  if (combo % 3 == 2) {
    d.coulomb_velocity = 0.7;
    d.cart.coulomb = 0.4;
    for (std::size_t i = 0; i < d.links.size(); ++i) d.links[i].coulomb = 0.02 * double(1 + i % 3);
  }
  return d;
}

/// A state far from the equilibria: x in ±1, angles uniform in ±π, rates in ±2, u in ±5.
struct State {
  Eigen::VectorXd q, v, qdd;
  double u = 0;
};

State random_state(int nv, std::mt19937& rng) {
  State s;
  s.q = random_vector(nv, EIGEN_PI, rng);
  s.q(0) = random_vector(1, 1.0, rng)(0);
  s.v = random_vector(nv, 2.0, rng);
  s.qdd = random_vector(nv, 3.0, rng);
  s.u = random_vector(1, 5.0, rng)(0);
  return s;
}

template <typename D>
Eigen::MatrixXd to_double(const Eigen::MatrixBase<D>& m) {
  Eigen::MatrixXd r(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) r(i, j) = value_of(m(i, j));
  return r;
}

/// The analytic results as one (n+1) × (2n+3) matrix [∂q̈/∂q ∂q̈/∂v ∂q̈/∂u].
template <typename Scalar, int N>
Eigen::MatrixXd forward_jacobian(const Data<Scalar, N>& data) {
  const Eigen::Index nv = data.dqdd_dq.rows();
  Eigen::MatrixXd J(nv, 2 * nv + 1);
  J << to_double(data.dqdd_dq), to_double(data.dqdd_dv), to_double(data.dqdd_du);
  return J;
}

/// Central differences in long double of f(q, v, u) ∈ R^{n+1} in (q, v, u), step 1e-6 relative.
template <typename F>
Eigen::MatrixXd central_differences(int nv, const State& s, F&& f) {
  VectorLD z(2 * nv + 1);
  for (int i = 0; i < nv; ++i) {
    z(i) = LD(s.q(i));
    z(nv + i) = LD(s.v(i));
  }
  z(2 * nv) = LD(s.u);
  Eigen::MatrixXd J(nv, 2 * nv + 1);
  for (int j = 0; j < 2 * nv + 1; ++j) {
    const LD h = LD(1e-6) * std::max(LD(1), std::abs(z(j)));
    VectorLD zp = z, zm = z;
    zp(j) += h;
    zm(j) -= h;
    const VectorLD d = (f(zp.head(nv), zp.segment(nv, nv), zp(2 * nv)) -
                        f(zm.head(nv), zm.segment(nv, nv), zm(2 * nv))) /
                       (zp(j) - zm(j));
    for (int i = 0; i < nv; ++i) J(i, j) = static_cast<double>(d(i));
  }
  return J;
}

/// ∂q̈/∂(q, v, u) by central differences of forward_dynamics in long double.
Eigen::MatrixXd forward_differences(const Description& d, const State& s) {
  const Model<LD> model(d);
  Data<LD> data(model);
  return central_differences(model.nv(), s, [&](const VectorLD& q, const VectorLD& v, LD u) {
    return VectorLD(forward_dynamics(model, data, q, v, u));
  });
}

/// ∂q̈/∂(q, v, u) by autodiff through forward_dynamics_crba (CRBA + RNEA + Cholesky).
Eigen::MatrixXd forward_autodiff(const Model<double>& model, const State& s) {
  const Model<AD> admodel = model.cast<AD>();
  Data<AD> data(admodel);
  const int nv = model.nv(), nd = 2 * nv + 1;
  VectorAD q(nv), v(nv);
  for (int i = 0; i < nv; ++i) {
    q(i) = AD(s.q(i), nd, i);
    v(i) = AD(s.v(i), nd, nv + i);
  }
  const AD u(s.u, nd, 2 * nv);
  const VectorAD qdd = forward_dynamics_crba(admodel, data, q, v, u);
  Eigen::MatrixXd J(nv, nd);
  for (int i = 0; i < nv; ++i) {
    if (qdd(i).derivatives().size() == 0)
      J.row(i).setZero();
    else
      J.row(i) = qdd(i).derivatives().transpose();
  }
  return J;
}

/// Each block of J ([∂/∂q ∂/∂v ∂/∂u]) against the reference to tol of the block's scale, at
/// least 1e-3 of the whole matrix's (a block that is exactly zero, e.g. ∂q̈/∂v of the
/// simplified single pendulum, is compared to the matrix's scale). Returns the largest
/// |J − ref| / scale over the blocks.
double check_blocks(const Eigen::MatrixXd& J, const Eigen::MatrixXd& ref, int nv, double tol) {
  double w = 0;
  const char* const names[3] = {"d/dq", "d/dv", "d/du"};
  const int start[3] = {0, nv, 2 * nv}, width[3] = {nv, nv, 1};
  for (int b = 0; b < 3 && b * nv < J.cols(); ++b) {
    if (start[b] >= J.cols()) break;
    const Eigen::MatrixXd Jb = J.middleCols(start[b], width[b]),
                          Rb = ref.middleCols(start[b], width[b]);
    const double scale = std::max(max_abs(Rb), 1e-3 * max_abs(ref));
    INFO("block " << std::string(names[b]) << " scale " << scale);
    IPEND_CHECK_CLOSE(Jb, Rb, tol * scale, tol);
    w = std::max(w, worst(Jb, Rb, scale, 0.0));
  }
  return w;
}

/// ∂τ/∂(q, v) of rnea by autodiff (q, v seeded, q̈ constant): an (n+1) × (2n+2) matrix.
Eigen::MatrixXd rnea_autodiff(const Model<double>& model, const State& s) {
  const Model<AD> admodel = model.cast<AD>();
  Data<AD> data(admodel);
  const int nv = model.nv(), nd = 2 * nv;
  VectorAD q(nv), v(nv), qdd(nv);
  for (int i = 0; i < nv; ++i) {
    q(i) = AD(s.q(i), nd, i);
    v(i) = AD(s.v(i), nd, nv + i);
    qdd(i) = AD(s.qdd(i), Eigen::VectorXd::Zero(nd));
  }
  const VectorAD tau = rnea(admodel, data, q, v, qdd);
  Eigen::MatrixXd J(nv, nd);
  for (int i = 0; i < nv; ++i) {
    if (tau(i).derivatives().size() == 0)
      J.row(i).setZero();
    else
      J.row(i) = tau(i).derivatives().transpose();
  }
  return J;
}

/// ∂τ/∂(q, v) of rnea by central differences in long double (the u column is dropped).
Eigen::MatrixXd rnea_differences(const Description& d, const State& s) {
  const Model<LD> model(d);
  Data<LD> data(model);
  const VectorLD qdd = as<LD>(s.qdd);
  const int nv = model.nv();
  return central_differences(nv, s,
                             [&](const VectorLD& q, const VectorLD& v, LD) {
                               return VectorLD(rnea(model, data, q, v, qdd));
                             })
      .leftCols(2 * nv);
}

}  // namespace

TEST_CASE(
    "forward_dynamics_derivatives equals long double central differences for every option at n = 1 "
    "… 12") {
  std::mt19937 rng(201);
  double worst_seen = 0;
  for (int n = 1; n <= 12; ++n) {
    for (int combo = 0; combo < kOptionCombos; ++combo) {
      const Description d = derivative_options(n, combo);
      INFO(describe_options(d));
      const Model<double> model(d);
      Data<double> data(model), ref(model);
      const State s = random_state(model.nv(), rng);
      INFO("q " << s.q.transpose() << " v " << s.v.transpose() << " u " << s.u);
      const Eigen::VectorXd qdd = forward_dynamics_derivatives(model, data, s.q, s.v, s.u);
      CHECK((qdd.array() == forward_dynamics(model, ref, s.q, s.v, s.u).array()).all());
      CHECK(&forward_dynamics_derivatives(model, data, s.q, s.v, s.u) == &data.qdd);
      worst_seen = std::max(worst_seen, check_blocks(forward_jacobian(data),
                                                     forward_differences(d, s), model.nv(), 1e-9));
    }
  }
  MESSAGE("worst |analytic − central differences (long double)| / block scale: " << worst_seen);
}

TEST_CASE("forward_dynamics_derivatives equals autodiff through CRBA + Cholesky for every option") {
  // Every option combination once (n cycling through 1 … 12), and n = 1 … 12 for a few.
  std::mt19937 rng(202);
  double worst_seen = 0;
  auto run = [&](int n, int combo) {
    const Description d = derivative_options(n, combo);
    INFO(describe_options(d));
    const Model<double> model(d);
    Data<double> data(model);
    const State s = random_state(model.nv(), rng);
    INFO("q " << s.q.transpose() << " v " << s.v.transpose() << " u " << s.u);
    forward_dynamics_derivatives(model, data, s.q, s.v, s.u);
    worst_seen = std::max(worst_seen, check_blocks(forward_jacobian(data),
                                                   forward_autodiff(model, s), model.nv(), 1e-10));
  };
  for (int combo = 0; combo < kOptionCombos; ++combo) run(1 + combo % 12, combo);
  for (int combo : {0, 57, 106})
    for (int n = 1; n <= 12; ++n) run(n, combo);
  MESSAGE("worst |analytic − autodiff| / block scale: " << worst_seen);
}

TEST_CASE("forward_dynamics_derivatives at n = 50 against central differences and autodiff") {
  std::mt19937 rng(203);
  double worst_fd = 0, worst_ad = 0;
  for (int combo :
       {0, 8, 45, 90}) {  // absolute, relative angles; simplified relative; acceleration
    const Description d = derivative_options(50, combo);
    INFO(describe_options(d));
    const Model<double> model(d);
    Data<double> data(model);
    const State s = random_state(model.nv(), rng);
    forward_dynamics_derivatives(model, data, s.q, s.v, s.u);
    const Eigen::MatrixXd J = forward_jacobian(data);
    worst_fd = std::max(worst_fd, check_blocks(J, forward_differences(d, s), model.nv(), 1e-9));
    if (combo == 0 || combo == 45)
      worst_ad = std::max(worst_ad, check_blocks(J, forward_autodiff(model, s), model.nv(), 1e-9));
  }
  MESSAGE("n = 50: worst vs central differences " << worst_fd << ", vs autodiff " << worst_ad);
}

TEST_CASE("rnea_derivatives equals autodiff of rnea and long double central differences") {
  std::mt19937 rng(204);
  double worst_ad = 0, worst_fd = 0;
  auto run = [&](int n, int combo) {
    const Description d = derivative_options(n, combo);
    INFO(describe_options(d));
    const Model<double> model(d);
    Data<double> data(model), ref(model);
    const int nv = model.nv();
    const State s = random_state(nv, rng);
    INFO("q " << s.q.transpose() << " v " << s.v.transpose() << " qdd " << s.qdd.transpose());
    rnea_derivatives(model, data, s.q, s.v, s.qdd);
    CHECK((data.M.array() == mass_matrix(model, ref, s.q).array()).all());
    Eigen::MatrixXd J(nv, 2 * nv);
    J << data.dtau_dq, data.dtau_dv;
    worst_fd = std::max(worst_fd, check_blocks(J, rnea_differences(d, s), nv, 1e-9));
    if (n <= 12) worst_ad = std::max(worst_ad, check_blocks(J, rnea_autodiff(model, s), nv, 1e-12));
  };
  for (int combo = 0; combo < kOptionCombos; ++combo) run(1 + combo % 12, combo);
  for (int combo : {3, 74, 125})
    for (int n = 1; n <= 12; ++n) run(n, combo);
  run(50, 0);
  run(50, 27);
  MESSAGE("rnea_derivatives: worst vs autodiff " << worst_ad << ", vs central differences "
                                                 << worst_fd);
}

TEST_CASE(
    "derivatives in float and long double and with compile-time link counts agree with double") {
  std::mt19937 rng(205);
  double worst_float = 0, worst_long = 0;
  for (int combo : {0, 9, 20, 33, 47, 70, 99, 127}) {
    for (int n : {1, 2, 5}) {
      const Description d = derivative_options(n, combo);
      INFO(describe_options(d));
      const Model<double> model(d);
      Data<double> data(model);
      const int nv = model.nv();
      const State s = random_state(nv, rng);
      forward_dynamics_derivatives(model, data, s.q, s.v, s.u);
      const Eigen::MatrixXd J = forward_jacobian(data);
      rnea_derivatives(model, data, s.q, s.v, s.qdd);
      const Eigen::MatrixXd Dq = data.dtau_dq, Dv = data.dtau_dv;

      const Model<float> fmodel(d);
      Data<float> fdata(fmodel);
      forward_dynamics_derivatives(fmodel, fdata, as<float>(s.q), as<float>(s.v), float(s.u));
      {
        INFO("float");
        worst_float = std::max(worst_float, check_blocks(forward_jacobian(fdata), J, nv, 1e-3));
      }
      rnea_derivatives(fmodel, fdata, as<float>(s.q), as<float>(s.v), as<float>(s.qdd));
      const double id_scale = max_abs(Dq) + max_abs(Dv);
      IPEND_CHECK_CLOSE(fdata.dtau_dq, Dq, 2e-4 * id_scale, 2e-4);
      IPEND_CHECK_CLOSE(fdata.dtau_dv, Dv, 2e-4 * id_scale, 2e-4);

      const Model<LD> lmodel(d);
      Data<LD> ldata(lmodel);
      forward_dynamics_derivatives(lmodel, ldata, as<LD>(s.q), as<LD>(s.v), LD(s.u));
      {
        INFO("long double");
        worst_long = std::max(worst_long, check_blocks(forward_jacobian(ldata), J, nv, 1e-12));
      }
      rnea_derivatives(lmodel, ldata, as<LD>(s.q), as<LD>(s.v), as<LD>(s.qdd));
      IPEND_CHECK_CLOSE(ldata.dtau_dq, Dq, 1e-13 * id_scale, 1e-13);
      IPEND_CHECK_CLOSE(ldata.dtau_dv, Dv, 1e-13 * id_scale, 1e-13);
    }
  }
  MESSAGE("worst vs double: float " << worst_float << ", long double " << worst_long);
}

template <int N>
void derivatives_fixed_vs_dynamic(std::mt19937& rng) {
  for (int combo = 0; combo < kOptionCombos; combo += 9) {
    const Description d = derivative_options(N, combo);
    INFO(describe_options(d) << " compile-time N " << N);
    const Model<double, N> fixed(d);
    Data<double, N> fdata(fixed);
    const Model<double> dynamic(d);
    Data<double> ddata(dynamic);
    const State s = random_state(N + 1, rng);
    const Eigen::Matrix<double, N + 1, 1> q = s.q, v = s.v, qdd = s.qdd;
    const Eigen::VectorXd qf = forward_dynamics_derivatives(fixed, fdata, q, v, s.u);
    const Eigen::VectorXd qd = forward_dynamics_derivatives(dynamic, ddata, s.q, s.v, s.u);
    IPEND_CHECK_CLOSE(qf, qd, 1e-14 * max_abs(qd), 1e-14);
    const Eigen::MatrixXd Jf = forward_jacobian(fdata), Jd = forward_jacobian(ddata);
    IPEND_CHECK_CLOSE(Jf, Jd, 1e-14 * max_abs(Jd), 1e-14);
    rnea_derivatives(fixed, fdata, q, v, qdd);
    rnea_derivatives(dynamic, ddata, s.q, s.v, s.qdd);
    const double id_scale = max_abs(ddata.dtau_dq) + max_abs(ddata.dtau_dv);
    IPEND_CHECK_CLOSE(fdata.dtau_dq, ddata.dtau_dq, 1e-14 * id_scale, 1e-14);
    IPEND_CHECK_CLOSE(fdata.dtau_dv, ddata.dtau_dv, 1e-14 * id_scale, 1e-14);
    CHECK((fdata.M.array() == ddata.M.array()).all());
  }
}

TEST_CASE("derivatives: compile-time link counts 2 and 5 agree with run time") {
  std::mt19937 rng(206);
  derivatives_fixed_vs_dynamic<2>(rng);
  derivatives_fixed_vs_dynamic<5>(rng);
}

TEST_CASE("derivatives reject bad arguments naming the field") {
  const Model<double> model(bogdanov());
  Data<double> data(model);
  const Eigen::Vector3d q(0.1, 0.2, 0.3), v(0.0, 0.5, -0.5), qdd(1.0, -1.0, 2.0);
  const Eigen::Vector2d short_vector(0.1, 0.2);
  Eigen::Vector3d nan_vector = v;
  nan_vector(1) = std::nan("");
  const double nan = std::nan("");
  CHECK_THROWS_WITH_AS(forward_dynamics_derivatives(model, data, q, v, nan),
                       "u: must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(
      forward_dynamics_derivatives(model, data, q, v, std::numeric_limits<double>::infinity()),
      "u: must be finite, got inf", InvalidArgument);
  CHECK_THROWS_WITH_AS(forward_dynamics_derivatives(model, data, short_vector, v, 1.0),
                       "q: expected 3 entries, got 2", InvalidArgument);
  CHECK_THROWS_WITH_AS(forward_dynamics_derivatives(model, data, q, nan_vector, 1.0),
                       "v[1]: must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(rnea_derivatives(model, data, q, v, short_vector),
                       "qdd: expected 3 entries, got 2", InvalidArgument);
  CHECK_THROWS_WITH_AS(rnea_derivatives(model, data, q, v, nan_vector),
                       "qdd[1]: must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(rnea_derivatives(model, data, nan_vector, v, qdd),
                       "q[1]: must be finite, got nan", InvalidArgument);
  CHECK_THROWS_WITH_AS(rnea_derivatives(model, data, q, short_vector, qdd),
                       "v: expected 3 entries, got 2", InvalidArgument);
  const Model<double, 2> fixed(bogdanov());
  Data<double, 2> fdata(fixed);
  CHECK_THROWS_WITH_AS(forward_dynamics_derivatives(fixed, fdata, q, v, nan),
                       "u: must be finite, got nan", InvalidArgument);
}
