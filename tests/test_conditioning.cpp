// SPDX-License-Identifier: MIT
// mass_matrix_condition_estimate and may_be_ill_conditioned (ipend/algorithm/conditioning.hpp): the
// estimate against its definition (Schur pivots and the greedy probe of crba's M, dense) for every
// model option and scalar type, against the exact cond₂(M) on random models, folded chains and the
// heavy-tip model (cond₂ ≈ 1e25, computed in 50-digit arithmetic from the model's description,
// since double cannot even hold that model's constants), and the error of q̈ against κ̂·ε behind the
// warning threshold (docs/MODEL_FILES.md, "Ill-conditioned models").
#include <filesystem>
#include <ipend/control/equilibria.hpp>
#include <ipend/io/json.hpp>

#include <Eigen/Dense>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <boost/multiprecision/eigen.hpp>

#include "support.hpp"

namespace ipend_test_conditioning {

using namespace ipend;
using namespace ipend::test;

namespace {

using LD = long double;
using MatLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
/// 50 significant digits: the heavy-tip model mixes 1e-12 and 1e12 kg, and its smallest eigenvalue
/// (~1e-12) sits 24 digits below its largest.
using HP = boost::multiprecision::number<boost::multiprecision::cpp_bin_float<50>,
                                         boost::multiprecision::et_off>;
using MatHP = Eigen::Matrix<HP, Eigen::Dynamic, Eigen::Dynamic>;
using VecHP = Eigen::Matrix<HP, Eigen::Dynamic, 1>;

/// The heavy-tip model: a cart and two 1 m links of 1e-12 kg under a 1e12 kg point tip.
Description heavy_tip_model() {
  Description d;
  d.cart.mass = 1e-12;
  d.links = {rod(1e-12, 1.0), rod(1e-12, 1.0)};
  d.links[1].weight.shape = Shape::point;
  d.links[1].weight.mass = 1e12;
  return d;
}

/// The same masses the other way round: a 1e12 kg cart under two links of 1e-12 kg. cond₂(M) is
/// as large, but nothing cancels: q̈ is exact.
Description heavy_cart_model() {
  Description d;
  d.cart.mass = 1e12;
  d.links = {rod(1e-12, 1.0), rod(1e-12, 1.0)};
  return d;
}

/// max over i of M_ii / d_i, d_i = 1 / ((M_{≥i})⁻¹)_ii the Schur pivot of the trailing block from i
/// (the cart's term, i = 0, only with `cart`): the estimate's definition, from M itself.
template <typename Matrix>
double pivot_ratio(const Matrix& M, bool cart) {
  using S = typename Matrix::Scalar;
  const Eigen::Index nv = M.rows();
  double worst = 1.0;
  for (Eigen::Index i = cart ? 0 : 1; i < nv; ++i) {
    const Matrix block = M.bottomRightCorner(nv - i, nv - i);
    const Matrix inverse = block.inverse();
    worst = std::max(worst, static_cast<double>(S(M(i, i) * inverse(0, 0))));
  }
  return worst;
}

/// The estimate's probe from M itself: the LDLᵀ of M taken from the last coordinate to the first
/// (the articulated-body order), forward substitution y = L⁻¹ b with b_k = ±√M_kk, each sign that
/// of the part of y_k the coordinates already taken give (+ for 0); returns bᵀM⁻¹b / bᵀD⁻¹b =
/// Σ y_k² / D_k / count, over the link block only without `cart`.
template <typename Matrix>
double greedy_probe(const Matrix& M, bool cart) {
  using S = typename Matrix::Scalar;
  using std::sqrt;
  const Eigen::Index nv = M.rows(), first = cart ? 0 : 1, count = nv - first;
  Matrix A(count, count);  // M's block in reverse order
  for (Eigen::Index i = 0; i < count; ++i)
    for (Eigen::Index j = 0; j < count; ++j) A(i, j) = M(nv - 1 - i, nv - 1 - j);
  Matrix L = Matrix::Identity(count, count);
  std::vector<S> D(static_cast<std::size_t>(count)), y(static_cast<std::size_t>(count));
  S energy = 0;
  for (Eigen::Index k = 0; k < count; ++k) {
    S dk = A(k, k);
    for (Eigen::Index j = 0; j < k; ++j) dk -= L(k, j) * L(k, j) * D[j];
    D[k] = dk;
    for (Eigen::Index i = k + 1; i < count; ++i) {
      S lik = A(i, k);
      for (Eigen::Index j = 0; j < k; ++j) lik -= L(i, j) * L(k, j) * D[j];
      L(i, k) = lik / dk;
    }
    S partial = 0;
    for (Eigen::Index j = 0; j < k; ++j) partial -= L(k, j) * y[j];
    const S w = sqrt(A(k, k));
    y[k] = partial + (partial >= 0 ? w : S(-w));
    energy += y[k] * y[k] / dk;
  }
  return static_cast<double>(S(energy / S(static_cast<double>(count))));
}

/// The estimate from M itself: max(pivot_ratio, greedy_probe).
template <typename Matrix>
double dense_estimate(const Matrix& M, bool cart) {
  return std::max(pivot_ratio(M, cart), greedy_probe(M, cart));
}

/// cond₂ of a symmetric positive definite M: λ_max(M) λ_max(M⁻¹), M⁻¹ formed in M's own scalar and
/// both largest eigenvalues found in double (the largest eigenvalue is well conditioned).
template <typename Matrix>
double cond2(const Matrix& M) {
  const Matrix inverse = M.inverse();
  const auto lambda_max = [](const Matrix& A) {
    Eigen::MatrixXd a(A.rows(), A.cols());
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      for (Eigen::Index j = 0; j < A.cols(); ++j) a(i, j) = static_cast<double>(A(i, j));
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a, Eigen::EigenvaluesOnly);
    return es.eigenvalues().maxCoeff();
  };
  return lambda_max(M) * lambda_max(inverse);
}

/// D^{-1/2} M D^{-1/2}, D = diag(M) (Jacobi scaling), of the whole M or (without `cart`) of its
/// link block.
template <typename Matrix>
Matrix jacobi_scaled(const Matrix& M, bool cart = true) {
  using std::sqrt;
  const Eigen::Index first = cart ? 0 : 1, count = M.rows() - first;
  Matrix S(count, count);
  for (Eigen::Index i = 0; i < count; ++i)
    for (Eigen::Index j = 0; j < count; ++j)
      S(i, j) = M(first + i, first + j) / sqrt(M(first + i, first + i) * M(first + j, first + j));
  return S;
}

/// cond₂ of the Jacobi-scaled M.
template <typename Matrix>
double scaled_cond2(const Matrix& M) {
  return cond2(jacobi_scaled(M));
}

/// λ_max(S⁻¹) of the Jacobi-scaled M (or its link block), in long double.
double lambda_max_inverse(const MatLD& M, bool cart) {
  const MatLD S = jacobi_scaled(M, cart);
  const Eigen::SelfAdjointEigenSolver<MatLD> es(S, Eigen::EigenvaluesOnly);
  return static_cast<double>(1.0L / es.eigenvalues().minCoeff());
}

/// M_φ(q) and the right-hand side (F, g β_j sin φ_j) at rest (v = 0, so no friction and no
/// velocity terms), in 50 digits from the description itself (Model's constants are doubles):
/// M = [m, β_j cos φ_j; β_j cos φ_j, α_jk cos(φ_j − φ_k)], α_jj = α_j, α_jk = L_j β_k (j < k)
/// (closed_form.hpp's Lagrangian). For top/cw absolute angles, where q = (x, φ).
struct ExactSystem {
  MatHP M;
  VecHP rhs;
};
ExactSystem exact_at_rest(const Description& d, const Eigen::VectorXd& q, double F) {
  using std::cos;
  using std::sin;
  REQUIRE(d.frame.reference == Reference::top);
  REQUIRE(d.frame.direction == Direction::cw);
  REQUIRE(d.angles == Angles::absolute);
  REQUIRE(d.input == Input::force);
  REQUIRE(!d.simplified);
  const int n = static_cast<int>(d.links.size());
  std::vector<HP> m(n + 1), h(n + 1), Io(n + 1), L(n + 1), beta(n + 1), alpha(n + 1);
  HP total = d.cart.mass;
  for (int i = 1; i <= n; ++i) {
    const LinkSpec& l = d.links[static_cast<std::size_t>(i - 1)];
    const HP c = l.com ? HP(*l.com) : HP(l.length) / 2;
    const HP J = l.inertia ? HP(*l.inertia) : HP(l.mass) * HP(l.length) * HP(l.length) / 12;
    m[i] = l.mass;
    h[i] = HP(l.mass) * c;
    Io[i] = J + HP(l.mass) * c * c;
    L[i] = l.length;
    if (l.weight.shape != Shape::none) {
      const HP p = l.weight.position ? HP(*l.weight.position) : HP(l.length);
      m[i] += HP(l.weight.mass);
      h[i] += HP(l.weight.mass) * p;
      Io[i] += HP(weight_inertia(l.weight)) + HP(l.weight.mass) * p * p;
    }
    total += m[i];
  }
  HP outboard = 0;
  for (int j = n; j >= 1; --j) {
    beta[j] = h[j] + L[j] * outboard;
    alpha[j] = Io[j] + L[j] * L[j] * outboard;
    outboard += m[j];
  }
  ExactSystem e{MatHP::Zero(n + 1, n + 1), VecHP::Zero(n + 1)};
  e.M(0, 0) = total;
  e.rhs(0) = F;
  for (int j = 1; j <= n; ++j) {
    const HP phi = q(j);
    e.M(0, j) = e.M(j, 0) = beta[j] * cos(phi);
    e.M(j, j) = alpha[j];
    e.rhs(j) = HP(d.gravity) * beta[j] * sin(phi);
    for (int k = j + 1; k <= n; ++k) e.M(j, k) = e.M(k, j) = L[j] * beta[k] * cos(phi - HP(q(k)));
  }
  return e;
}

/// q̈ of the exact system, and its error against a computed q̈ in the norm weighted by √M_ii
/// (the same units in every entry): ‖W(q̈ − q̈*)‖ / ‖W q̈*‖.
double weighted_error(const ExactSystem& e, const Eigen::VectorXd& qdd) {
  using std::sqrt;
  const VecHP exact = e.M.inverse() * e.rhs;
  HP err = 0, norm = 0;
  for (Eigen::Index i = 0; i < exact.size(); ++i) {
    const HP w = sqrt(e.M(i, i));
    err += (w * (HP(qdd(i)) - exact(i))) * (w * (HP(qdd(i)) - exact(i)));
    norm += (w * exact(i)) * (w * exact(i));
  }
  return static_cast<double>(sqrt(err / norm));
}

/// A random physical model: masses 0.1–10 kg (cart to 30), lengths 0.1–2 m, any CoG, inertias
/// from 0 to twice a rod's, a weight on a third of the links, any frame and angle convention.
Description random_model(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
  Description d;
  d.cart.mass = log_uniform(0.1, 30.0);
  d.frame = all_frames()[static_cast<std::size_t>(rng() % 8)];
  d.angles = rng() % 2 ? Angles::relative : Angles::absolute;
  for (int i = 0; i < n; ++i) {
    LinkSpec l = rod(log_uniform(0.1, 10.0), log_uniform(0.1, 2.0));
    l.com = l.length * (0.1 + 0.9 * u(rng));
    l.inertia = l.mass * l.length * l.length / 12.0 * (2.0 * u(rng));
    if (u(rng) < 1.0 / 3.0) {
      l.weight.shape = Shape::sphere;
      l.weight.mass = log_uniform(0.1, 10.0);
      l.weight.radius = 0.05;
    }
    d.links.push_back(l);
  }
  return d;
}

/// The user's q of d for the absolute-angle twin: θ_i ← Σ_{k≤i} θ_k for relative angles.
Eigen::VectorXd absolute_twin_q(const Description& d, const Eigen::VectorXd& q) {
  Eigen::VectorXd qa = q;
  if (d.angles == Angles::relative)
    for (Eigen::Index i = 2; i < q.size(); ++i) qa(i) = qa(i - 1) + q(i);
  return qa;
}

}  // namespace

TEST_CASE_TEMPLATE("conditioning: the estimate is its definition on M_phi's dense factorization",
                   Scalar, IPEND_SCALARS) {
  // Reference: crba's M of the absolute-angle twin (M_φ up to the signs s) in long double, its
  // Schur pivots and greedy probe taken from the tip inward; the cart's terms only when ẍ is not
  // known. Where the probe is the larger term, that checks the probe itself.
  std::mt19937 rng(11);
  int probe_wins = 0, cases = 0;
  for (int n : {1, 2, 3, 6}) {
    for (int combo = 0; combo < kOptionCombos; combo += 3) {
      const Description d = option_combination(n, combo, static_cast<unsigned>(n + combo), {});
      Description twin = d;
      twin.angles = Angles::absolute;
      twin.simplified = false;
      twin.input = Input::force;
      const Model<Scalar> model(d);
      const Model<LD> reference(twin);
      Data<LD> data(reference);
      const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng);
      const MatLD M = crba(reference, data, absolute_twin_q(d, q).cast<LD>());
      const bool cart = d.input == Input::force && !d.simplified;
      const double pivots = pivot_ratio(M, cart), probe = greedy_probe(M, cart);
      const double got = value_of(mass_matrix_condition_estimate(model, as<Scalar>(q)));
      INFO(describe_options(d) << " combo " << combo << " estimate " << got << " pivots " << pivots
                               << " probe " << probe);
      CHECK(close(got, std::max(pivots, probe), 0.0, 10 * tolerance<Scalar>()));
      CHECK(got >= 1.0);
      // The pivot terms never exceed the carried-inertia ratio, the whole estimate 4 nv times it.
      CHECK(pivots <= value_of(model.carried_inertia_ratio()) * (1 + 1e-12));
      CHECK(got <= 4 * (n + 1) * value_of(model.carried_inertia_ratio()));
      probe_wins += probe > pivots;
      ++cases;
    }
  }
  MESSAGE("the probe is the larger term in " << probe_wins << " of " << cases << " cases");
  CHECK(probe_wins > cases / 10);
}

TEST_CASE_TEMPLATE("conditioning: the estimate does not change with the unit of length", Scalar,
                   IPEND_SCALARS) {
  // Lengths in mm instead of m: M's angle rows and columns scale by 1e3, so cond₂(M) changes by
  // up to 1e6, but the scaled pivots do not (the estimate is invariant to diagonal scaling).
  Description d = bogdanov();
  d.links[1].weight.shape = Shape::sphere;
  d.links[1].weight.mass = 0.25;
  d.links[1].weight.radius = 0.05;
  Description mm = d;
  for (LinkSpec& l : mm.links) {
    l.inertia = l.mass * l.length * l.length / 12.0 * 1e6;
    l.length *= 1e3;
    l.weight.radius *= 1e3;
  }
  mm.gravity *= 1e3;
  const Eigen::VectorXd q = (Eigen::VectorXd(3) << 0.2, 0.4, -1.1).finished();
  const double in_m = value_of(mass_matrix_condition_estimate(Model<Scalar>(d), as<Scalar>(q)));
  const double in_mm = value_of(mass_matrix_condition_estimate(Model<Scalar>(mm), as<Scalar>(q)));
  CHECK(close(in_m, in_mm, 0.0, 10 * tolerance<Scalar>()));
  const Model<LD> a(d), b(mm);
  Data<LD> da(a), db(b);
  const MatLD Ma = crba(a, da, q.cast<LD>()), Mb = crba(b, db, q.cast<LD>());
  CHECK(cond2(Mb) > 1e3 * cond2(Ma));
}

TEST_CASE("conditioning: the estimate against the exact cond2(M) of random models") {
  // Theorem: κ̂ ≤ cond₂(S) ≤ nv · cond₂(M_φ), S the Jacobi-scaled M_φ (M_φ = the user's M for
  // absolute angles, up to signs). Measured: how far above κ̂ cond₂ of the user's M and cond₂(S)
  // lie; the figures printed here are the ones docs/MODEL_FILES.md quotes.
  std::mt19937 rng(2026);
  double lo_user = 1e300, hi_user = 0, lo_scaled = 1e300, hi_scaled = 0, hi_estimate = 0,
         hi_lambda = 0;
  for (int n : {1, 2, 3, 4, 6, 10}) {
    for (int k = 0; k < 40; ++k) {
      const Description d = random_model(n, rng);
      Description twin = d;
      twin.angles = Angles::absolute;
      const Eigen::VectorXd q = random_vector(n + 1, 3.2, rng);
      const Model<LD> user(d), phi(twin);
      Data<LD> du(user), dp(phi);
      const MatLD Mq = crba(user, du, q.cast<LD>());
      const MatLD Mphi = crba(phi, dp, absolute_twin_q(d, q).cast<LD>());
      const double estimate = mass_matrix_condition_estimate(Model<double>(d), q);
      const double c_user = cond2(Mq), c_phi = cond2(Mphi), c_scaled = scaled_cond2(Mphi);
      INFO(describe_options(d) << " estimate " << estimate << " cond2(M) " << c_user
                               << " cond2(M_phi) " << c_phi << " cond2(S) " << c_scaled);
      const double lambda = lambda_max_inverse(Mphi, true);
      CHECK(estimate <= lambda * (1 + 1e-9));
      CHECK(lambda <= c_scaled * (1 + 1e-9));
      CHECK(c_scaled <= (n + 1) * c_phi * (1 + 1e-9));
      CHECK(estimate <= (n + 1) * c_user);
      hi_lambda = std::max(hi_lambda, lambda / estimate);
      lo_user = std::min(lo_user, c_user / estimate);
      hi_user = std::max(hi_user, c_user / estimate);
      lo_scaled = std::min(lo_scaled, c_scaled / estimate);
      hi_scaled = std::max(hi_scaled, c_scaled / estimate);
      hi_estimate = std::max(hi_estimate, estimate);
    }
  }
  MESSAGE("cond2(M) / estimate in ["
          << lo_user << ", " << hi_user << "], cond2(S) / estimate in [" << lo_scaled << ", "
          << hi_scaled << "], lambda_max(S^-1) / estimate <= " << hi_lambda << ", largest estimate "
          << hi_estimate);
  CHECK(hi_lambda < 20);
  CHECK(hi_estimate < 1e4);  // physical models stay far below the threshold
}

TEST_CASE("conditioning: the probe finds the folded modes that the pivots miss") {
  // Light links under a heavy tip, with two neighbouring links aligned or opposed (to 1e-3 rad),
  // or all of them aligned: there the chain folds about the tip at almost no cost, a mode that
  // needs the cart held, which no trailing-block pivot sees (they are up to 1e4 low there). Also
  // the margin of may_be_ill_conditioned: the estimate stays below 4 nv · carried_inertia_ratio.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double worst = 0, worst_margin = 0;
  for (int n : {2, 3, 5, 8}) {
    for (int k = 0; k <= 10; k += 2) {
      for (const bool acceleration : {false, true}) {
        Description d;
        d.cart.mass = std::pow(10.0, -k / 2.0);
        d.input = acceleration ? Input::acceleration : Input::force;
        for (int i = 0; i < n; ++i) d.links.push_back(rod(std::pow(10.0, -k / 2.0), 1.0));
        d.links.back().weight.shape = Shape::point;
        d.links.back().weight.mass = std::pow(10.0, k / 2.0);
        const Model<double> model(d);
        const Model<LD> reference(d);
        Data<LD> data(reference);
        for (int t = 0; t < 12; ++t) {
          Eigen::VectorXd q = random_vector(n + 1, 3.0, rng);
          const int j = 1 + static_cast<int>(rng() % static_cast<unsigned>(n - 1));
          if (t % 3 == 0) q(j + 1) = q(j) + 1e-3 * u(rng);
          if (t % 3 == 1) q(j + 1) = q(j) + 3.141592653589793 + 1e-3 * u(rng);
          if (t % 3 == 2)
            for (int i = 2; i <= n; ++i) q(i) = q(1) + 1e-3 * u(rng);
          const MatLD M = crba(reference, data, q.cast<LD>());
          const double estimate = mass_matrix_condition_estimate(model, q);
          const double lambda = lambda_max_inverse(M, !acceleration);
          INFO("n " << n << " k " << k << " acceleration " << acceleration << " t " << t
                    << " estimate " << estimate << " lambda_max(S^-1) " << lambda << " pivots "
                    << pivot_ratio(M, !acceleration));
          CHECK(estimate <= lambda * (1 + 1e-6));
          CHECK(lambda <= 20 * estimate);
          worst = std::max(worst, lambda / estimate);
          worst_margin = std::max(worst_margin,
                                  estimate / ((n + 1) * value_of(model.carried_inertia_ratio())));
        }
      }
    }
  }
  MESSAGE("folded chains: lambda_max(S^-1) / estimate <= "
          << worst << ", estimate / (nv carried_inertia_ratio) <= " << worst_margin);
  CHECK(worst_margin < 4);
}

TEST_CASE("conditioning: no example model can be ill-conditioned") {
  // may_be_ill_conditioned is false for each (so the Python calls skip the estimate), with orders
  // of magnitude to spare, and the estimate is small at the equilibria and random states.
  std::mt19937 rng(5);
  double largest = 0;
  int files = 0;
  for (const std::filesystem::directory_entry& f :
       std::filesystem::directory_iterator(std::string(IPEND_SOURCE_DIR) + "/examples/models")) {
    if (f.path().extension() != ".json") continue;
    const Model<double> model(load_model(f.path().string()));
    const int nv = model.nv();
    INFO(f.path().filename().string());
    CHECK(!may_be_ill_conditioned(model));
    largest = std::max(largest, 4.0 * nv * model.carried_inertia_ratio());
    for (const bool up : {true, false}) {
      const Eigen::VectorXd q = equilibrium_state(model, std::vector<bool>(nv - 1, up));
      CHECK(mass_matrix_condition_estimate(model, q) < 1e3);
    }
    for (int k = 0; k < 20; ++k)
      CHECK(mass_matrix_condition_estimate(model, random_vector(nv, 3.2, rng)) < 1e3);
    ++files;
  }
  MESSAGE("examples/models: the largest 4 nv carried_inertia_ratio is " << largest);
  CHECK(files >= 10);
  CHECK(largest < 1e6);
}

TEST_CASE("conditioning: the heavy-tip model is flagged and its qdd is wrong") {
  const Description d = heavy_tip_model();
  const Model<double> model(d);
  Data<double> data(model);
  const Eigen::VectorXd q = (Eigen::VectorXd(3) << 0.0, 0.3, 0.5).finished();
  const ExactSystem e = exact_at_rest(d, q, 0.0);
  const double exact_cond = cond2(e.M), exact_estimate = dense_estimate(e.M, true);
  MESSAGE("heavy-tip model at q = (0, 0.3, 0.5): cond2(M) "
          << exact_cond << ", cond2(S) " << scaled_cond2(e.M) << ", exact estimate "
          << exact_estimate);
  CHECK(exact_cond > 1e24);
  CHECK(exact_cond < 1e26);
  CHECK(exact_estimate <= scaled_cond2(e.M) * (1 + 1e-9));
  CHECK(exact_cond / exact_estimate < 100);
  // In double the pivot D_0 ≈ 1e-12 is all rounding error (terms of 1e12 cancel): the estimate
  // saturates near 1/ε or is +∞, above the threshold either way, and so is the model's bound.
  const double estimate = mass_matrix_condition_estimate(model, q);
  CHECK(estimate > 1e15);
  CHECK(estimate > mass_matrix_condition_threshold);
  CHECK(may_be_ill_conditioned(model));
  CHECK(mass_matrix_condition_estimate(Model<LD>(d), q.cast<LD>()) >
        mass_matrix_condition_threshold);
  // And the warning is deserved: the double qdd is off by far more than its own size.
  const Eigen::VectorXd qdd = forward_dynamics(model, data, q, Eigen::VectorXd::Zero(3), 0.0);
  CHECK(weighted_error(e, qdd) > 0.1);
  // Upright (links aligned) the factorization breaks down: a pivot ≤ 0, estimate +∞.
  CHECK(std::isinf(mass_matrix_condition_estimate(model, Eigen::VectorXd::Zero(3))));
}

TEST_CASE("conditioning: a heavy cart under light links has cond2(M) of 1e24 and no warning") {
  // Why the estimate is scaled: the same 1e24 mass ratio with the heavy body at the root loses
  // nothing, and a mass-ratio rule (or cond₂(M)) would refuse or flag a model whose qdd is exact.
  const Description d = heavy_cart_model();
  const Model<double> model(d);
  Data<double> data(model);
  std::mt19937 rng(4);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_vector(3, 3.2, rng);
    const ExactSystem e = exact_at_rest(d, q, 1.0);
    CHECK(cond2(e.M) > 1e23);
    const double estimate = mass_matrix_condition_estimate(model, q);
    CHECK(estimate < 10);
    CHECK(estimate == doctest::Approx(dense_estimate(e.M, true)).epsilon(1e-12));
    const Eigen::VectorXd qdd = forward_dynamics(model, data, q, Eigen::VectorXd::Zero(3), 1.0);
    const VecHP exact = e.M.inverse() * e.rhs;
    for (int i = 0; i < 3; ++i)
      CHECK(std::abs(qdd(i) - static_cast<double>(exact(i))) <=
            1e-13 * std::abs(static_cast<double>(exact(i))));
  }
  CHECK(!may_be_ill_conditioned(model));
}

TEST_CASE("conditioning: qdd's error grows as the estimate times epsilon (the threshold)") {
  // Cart and links of 10^(−k/2) kg under a 10^(k/2) kg tip, k = 0 … 14: the weighted relative
  // error of forward_dynamics' qdd against the 50-digit solution, divided by κ̂ ε. Its range
  // (printed) is what docs/MODEL_FILES.md quotes for "digits left ≈ 16 − log10 κ̂".
  std::mt19937 rng(8);
  const double eps = std::numeric_limits<double>::epsilon();
  double lo = 1e300, hi = 0;
  for (int n : {2, 3, 5}) {
    for (int k = 0; k <= 14; k += 2) {
      Description d;
      d.cart.mass = std::pow(10.0, -k / 2.0);
      for (int i = 0; i < n; ++i) d.links.push_back(rod(std::pow(10.0, -k / 2.0), 1.0));
      d.links.back().weight.shape = Shape::point;
      d.links.back().weight.mass = std::pow(10.0, k / 2.0);
      const Model<double> model(d);
      Data<double> data(model);
      for (int t = 0; t < 4; ++t) {
        const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng);
        const ExactSystem e = exact_at_rest(d, q, 1.0);
        const double estimate = mass_matrix_condition_estimate(model, q);
        const Eigen::VectorXd qdd =
            forward_dynamics(model, data, q, Eigen::VectorXd::Zero(n + 1), 1.0);
        const double ratio = weighted_error(e, qdd) / (estimate * eps);
        INFO("n " << n << " k " << k << " estimate " << estimate << " error/(estimate eps) "
                  << ratio);
        CHECK(ratio < 50);
        if (estimate > 1e6) {  // rounding dominates: record how close the estimate predicts it
          lo = std::min(lo, ratio);
          hi = std::max(hi, ratio);
        }
      }
    }
  }
  MESSAGE("error / (estimate * eps) in [" << lo << ", " << hi << "] where estimate > 1e6");
  CHECK(hi > 0.1);  // the estimate is not a wild overstatement either
}

}  // namespace ipend_test_conditioning
