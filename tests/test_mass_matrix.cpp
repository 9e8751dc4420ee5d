// SPDX-License-Identifier: MIT
// mass_matrix and bias_forces (lagrangian_form.hpp) against the textbook CRBA and RNEA
// (crba.hpp, rnea.hpp) for every combination of the model options (8 frames × angles ×
// friction × simplified × input, with a weight of every shape on some link), n = 1 … 12 and 50;
// M against the kinetic energy of the independent Lagrangian (tests/lagrangian.hpp); exact
// symmetry; every scalar type; compile-time link counts; argument checks.
#include <algorithm>
#include <ipend/algorithm/crba.hpp>
#include <ipend/algorithm/lagrangian_form.hpp>
#include <ipend/algorithm/rnea.hpp>
#include <limits>

#include "lagrangian.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// The option combinations of this file (test::option_combination with its own seeds).
Description mass_options(int n, int combo) {
  return option_combination(n, combo, static_cast<unsigned>(1000 + 131 * n + combo),
                            WeightPlacement{0.15, 0.6, 1});
}

/// A state far from the equilibria: x in ±1, angles uniform in ±π, rates in ±2.
void mass_state(int nv, std::mt19937& rng, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  q = random_vector(nv, EIGEN_PI, rng);
  q(0) = random_vector(1, 1.0, rng)(0);
  v = random_vector(nv, 2.0, rng);
}

/// The size of the terms h is made of (its entries may cancel): |M|·|v|² + g·Σβ + Σδ·|v|.
double bias_scale(const Model<double>& model, const Eigen::MatrixXd& M, const Eigen::VectorXd& v) {
  const double vmax = v.cwiseAbs().maxCoeff();
  return max_abs(M) * vmax * vmax + model.gravity() * model.beta().sum() +
         model.damping().sum() * vmax;
}

}  // namespace

TEST_CASE(
    "mass_matrix and bias_forces equal crba and bias_forces_rnea for every option at n = 1 … 12 "
    "and 50") {
  constexpr double tol = 1e-13;
  std::mt19937 rng(101);
  double worst_m = 0, worst_h = 0;
  int asymmetric = 0;
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 50}) {
    for (int combo = 0; combo < kOptionCombos; ++combo) {
      const Description d = mass_options(n, combo);
      INFO(describe_options(d));
      const Model<double> model(d);
      Data<double> data(model), ref(model);
      for (int k = 0; k < (n == 50 ? 1 : 2); ++k) {
        Eigen::VectorXd q, v;
        mass_state(model.nv(), rng, q, v);
        INFO("q " << q.transpose() << " v " << v.transpose());
        const Eigen::MatrixXd M = mass_matrix(model, data, q);
        const Eigen::MatrixXd Mref = crba(model, ref, q);
        const double mscale = max_abs(Mref);
        IPEND_CHECK_CLOSE(M, Mref, tol * mscale, tol);
        worst_m = std::max(worst_m, worst(M, Mref, mscale, 0.0));
        if (!d.simplified) {
          const bool symmetric = (M.array() == M.transpose().array()).all();
          CHECK(symmetric);
          asymmetric += symmetric ? 0 : 1;
        }
        const Eigen::VectorXd h = bias_forces(model, data, q, v);
        const Eigen::VectorXd href = bias_forces_rnea(model, ref, q, v);
        const double hscale = bias_scale(model, Mref, v);
        IPEND_CHECK_CLOSE(h, href, tol * hscale, tol);
        worst_h = std::max(worst_h, worst(h, href, hscale, 0.0));
        if (d.simplified) CHECK(h(0) == 0.0);
      }
    }
  }
  MESSAGE("worst |mass_matrix − crba| / max|M|: "
          << worst_m
          << ", worst |bias_forces − bias_forces_rnea| / (|M||v|² + gΣβ + Σδ|v|): " << worst_h);
  CHECK(asymmetric == 0);
}

TEST_CASE("mass_matrix equals the Hessian of the independent Lagrangian's kinetic energy") {
  // T = ½ vᵀ M v, so ∂T/∂v at v = e_j is column j of M: one autodiff pass per column.
  std::mt19937 rng(102);
  double worst_seen = 0;
  for (int n : {1, 2, 3, 5, 8, 12}) {
    for (int combo = 0; combo < 32; ++combo) {  // every frame, angles, friction; not simplified
      const Description d = mass_options(n, combo + 3 * n);
      if (d.simplified) continue;
      INFO(describe_options(d));
      const Model<double> model(d);
      Data<double> data(model);
      Eigen::VectorXd q, v;
      mass_state(model.nv(), rng, q, v);
      const Eigen::MatrixXd M = mass_matrix(model, data, q);
      const Lagrangian<AD> lagrangian{d};
      const int nv = model.nv();
      Eigen::MatrixXd H(nv, nv);
      for (int j = 0; j < nv; ++j) {
        Eigen::Matrix<AD, Eigen::Dynamic, 1> va(nv);
        for (int i = 0; i < nv; ++i) va(i) = AD(i == j ? 1.0 : 0.0, nv, i);
        AD T, V;
        lagrangian.energies(q, va, T, V);
        H.col(j) = T.derivatives();
      }
      IPEND_CHECK_CLOSE(M, H, 1e-13 * max_abs(H), 1e-13);
      worst_seen = std::max(worst_seen, worst(M, H, max_abs(H), 0.0));
    }
  }
  MESSAGE("worst |mass_matrix − ∂²T/∂v²| / max|M|: " << worst_seen);
}

TEST_CASE_TEMPLATE("mass_matrix and bias_forces in every scalar type", Scalar, IPEND_SCALARS) {
  std::mt19937 rng(103);
  const double tol = tolerance<Scalar>();
  for (int combo : {0, 9, 18, 27, 36, 45, 86, 127}) {
    for (int n : {1, 3, 7}) {
      const Description d = mass_options(n, combo);
      INFO(describe_options(d));
      const Model<double> model(d);
      Data<double> data(model);
      const Model<Scalar> smodel(d);
      Data<Scalar> sdata(smodel), sref(smodel);
      Eigen::VectorXd q, v;
      mass_state(model.nv(), rng, q, v);
      const Eigen::MatrixXd M = mass_matrix(model, data, q);
      const Eigen::VectorXd h = bias_forces(model, data, q, v);
      const double hscale = bias_scale(model, M, v);
      using MatrixS = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
      using VectorS = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
      const MatrixS Ms = mass_matrix(smodel, sdata, as<Scalar>(q));
      const VectorS hs = bias_forces(smodel, sdata, as<Scalar>(q), as<Scalar>(v));
      // Against double, and against the references in the same type.
      IPEND_CHECK_CLOSE(Ms, M, tol * max_abs(M), tol);
      IPEND_CHECK_CLOSE(hs, h, tol * hscale, tol);
      IPEND_CHECK_CLOSE(Ms, crba(smodel, sref, as<Scalar>(q)), tol * max_abs(M), tol);
      IPEND_CHECK_CLOSE(hs, bias_forces_rnea(smodel, sref, as<Scalar>(q), as<Scalar>(v)),
                        tol * hscale, tol);
      if (!d.simplified) {
        bool symmetric = true;
        for (Eigen::Index i = 0; i < Ms.rows(); ++i)
          for (Eigen::Index j = 0; j < i; ++j)
            symmetric = symmetric && value_of(Ms(i, j)) == value_of(Ms(j, i));
        CHECK(symmetric);
      }
    }
  }
}

TEST_CASE("mass_matrix and bias_forces carry autodiff derivatives equal to crba's and rnea's") {
  // q and v seeded: the derivatives of M and h in q and v follow the same algebra as the values.
  std::mt19937 rng(104);
  for (int combo : {0, 13, 26, 39, 52, 101}) {
    for (int n : {2, 4}) {
      const Description d = mass_options(n, combo);
      INFO(describe_options(d));
      const Model<AD> model(d);
      Data<AD> data(model), ref(model);
      const int nv = model.nv();
      Eigen::VectorXd q, v;
      mass_state(nv, rng, q, v);
      Eigen::Matrix<AD, Eigen::Dynamic, 1> qa(nv), va(nv);
      for (int i = 0; i < nv; ++i) {
        qa(i) = AD(q(i), 2 * nv, i);
        va(i) = AD(v(i), 2 * nv, nv + i);
      }
      const Eigen::Matrix<AD, Eigen::Dynamic, Eigen::Dynamic> M = mass_matrix(model, data, qa);
      const Eigen::Matrix<AD, Eigen::Dynamic, Eigen::Dynamic> Mref = crba(model, ref, qa);
      const Eigen::Matrix<AD, Eigen::Dynamic, 1> h = bias_forces(model, data, qa, va);
      const Eigen::Matrix<AD, Eigen::Dynamic, 1> href = bias_forces_rnea(model, ref, qa, va);
      for (int i = 0; i < nv; ++i) {
        INFO("row " << i);
        for (int j = 0; j < nv; ++j) {
          Eigen::VectorXd a = M(i, j).derivatives(), b = Mref(i, j).derivatives();
          if (a.size() == 0) a = Eigen::VectorXd::Zero(2 * nv);  // a constant entry
          if (b.size() == 0) b = Eigen::VectorXd::Zero(2 * nv);
          IPEND_CHECK_CLOSE(a, b, 1e-12, 1e-12);
        }
        IPEND_CHECK_CLOSE(h(i).derivatives(), href(i).derivatives(), 1e-11, 1e-11);
      }
    }
  }
}

TEST_CASE("mass_matrix and bias_forces: compile-time Model<double 3> equals run time bit for bit") {
  std::mt19937 rng(105);
  for (int combo = 0; combo < kOptionCombos; combo += 5) {
    const Description d = mass_options(3, combo);
    INFO(describe_options(d));
    const Model<double, 3> fixed(d);
    Data<double, 3> fdata(fixed);
    const Model<double> dynamic(d);
    Data<double> ddata(dynamic);
    Eigen::VectorXd q, v;
    mass_state(4, rng, q, v);
    const Eigen::Vector4d qf = q, vf = v;
    const Eigen::Matrix4d Mf = mass_matrix(fixed, fdata, qf);
    const Eigen::MatrixXd Md = mass_matrix(dynamic, ddata, q);
    CHECK((Mf.array() == Md.array()).all());
    const Eigen::Vector4d hf = bias_forces(fixed, fdata, qf, vf);
    const Eigen::VectorXd hd = bias_forces(dynamic, ddata, q, v);
    CHECK((hf.array() == hd.array()).all());
  }
}

TEST_CASE("mass_matrix and bias_forces reject bad arguments naming the field") {
  const Model<double> model(bogdanov());
  Data<double> data(model);
  const Eigen::Vector3d q(0.1, 0.2, 0.3), v(0.0, 0.5, -0.5);
  const Eigen::Vector2d short_q(0.1, 0.2);
  Eigen::Vector3d nan_v = v, nan_q = q;
  nan_v(1) = std::nan("");
  nan_q(2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(mass_matrix(model, data, short_q), "q: expected 3 entries, got 2",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(mass_matrix(model, data, nan_q), "q[2]: must be finite, got inf",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(bias_forces(model, data, short_q, v), "q: expected 3 entries, got 2",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(bias_forces(model, data, q, nan_v), "v[1]: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(bias_forces(model, data, q, Eigen::Vector4d::Zero()),
                       "v: expected 3 entries, got 4", InvalidArgument);
  const Model<double, 2> fixed(bogdanov());
  Data<double, 2> fdata(fixed);
  CHECK_THROWS_WITH_AS(bias_forces(fixed, fdata, q, nan_v), "v[1]: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(mass_matrix(fixed, fdata, Eigen::VectorXd(short_q)),
                       "q: expected 3 entries, got 2", InvalidArgument);
}
