// SPDX-License-Identifier: MIT
// The equation-error fit of the base parameters (estimation/base_parameter_fit.hpp) on synthetic
// truths: samples drawn from the library's own forward dynamics of a known model. Exact data give
// the truth back from a prior 30 % off; a noisy force gives estimates within their standard
// errors, which shrink as 1/sqrt(samples); a held cart and states at rest give exactly the
// directions the physics says they cannot determine.
#include <ipend/algorithm/forward_dynamics.hpp>
#include <ipend/estimation/base_parameter_fit.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// A double pendulum on a cart with viscous and Coulomb friction (v_c 0.3).
Description fit_truth(Input input) {
  Description d = chain(2, 91);
  d.input = input;
  d.coulomb_velocity = 0.3;
  d.cart.coulomb = 0.6;
  d.links[0].coulomb = 0.02;
  d.links[1].coulomb = 0.01;
  return d;
}

/// Random states and inputs, q̈ from the model; the input gets Gaussian noise of sd `noise`
/// after q̈ is computed (a force sensor's noise). `at_rest`: v = 0.
std::vector<DynamicsSample> samples_of(const Model<double>& model, int count, std::mt19937& rng,
                                       double noise = 0.0, bool at_rest = false,
                                       bool cart_held = false) {
  Data<double> data(model);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<DynamicsSample> r;
  for (int k = 0; k < count; ++k) {
    DynamicsSample s;
    s.q = random_vector(model.nv(), 3.0, rng);
    s.v = at_rest ? Eigen::VectorXd::Zero(model.nv()) : Eigen::VectorXd(random_vector(model.nv(), 1.0, rng));
    s.u = cart_held ? 0.0 : random_vector(1, 5.0, rng)(0);
    s.qdd = forward_dynamics(model, data, s.q, s.v, s.u);
    s.u += noise * gauss(rng);
    r.push_back(s);
  }
  return r;
}

/// |projection of x onto the span of the unit vectors in `basis`| / |x| (Gram–Schmidt).
double share_in_span(const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& basis) {
  std::vector<Eigen::VectorXd> q;
  for (Eigen::VectorXd b : basis) {
    for (const Eigen::VectorXd& e : q) b -= e.dot(b) * e;
    if (b.norm() > 1e-12) q.push_back(b / b.norm());
  }
  double s = 0;
  for (const Eigen::VectorXd& e : q) s += e.dot(x) * e.dot(x);
  return std::sqrt(s) / x.norm();
}

}  // namespace

TEST_CASE("base parameter fit: exact data give the truth back from a prior 30 % off") {
  const Model<double> model(fit_truth(Input::force));
  std::mt19937 rng(92);
  const std::vector<DynamicsSample> samples = samples_of(model, 200, rng);
  const Eigen::VectorXd truth = base_parameters(model);
  Eigen::VectorXd prior = truth;
  for (Eigen::Index k = 0; k < prior.size(); ++k) prior(k) *= k % 2 ? 0.7 : 1.3;
  const BaseParameterFit fit = fit_base_parameters(model, samples, prior);
  CHECK(fit.rank == base_parameter_count(2));
  CHECK(fit.unidentifiable.empty());
  CHECK(fit.rows == 3 * 200);
  IPEND_CHECK_CLOSE(fit.p, truth, 1e-10, 1e-9);
  CHECK(fit.residual_rms < 1e-10);
}

TEST_CASE("base parameter fit: a noisy force gives estimates within their standard errors") {
  const Model<double> model(fit_truth(Input::force));
  const Eigen::VectorXd truth = base_parameters(model);
  std::mt19937 rng(93);
  const double noise = 0.05;  // N
  const BaseParameterFit small = fit_base_parameters(model, samples_of(model, 400, rng, noise));
  const BaseParameterFit large = fit_base_parameters(model, samples_of(model, 1600, rng, noise));
  REQUIRE(small.rank == base_parameter_count(2));
  REQUIRE(large.rank == base_parameter_count(2));
  const std::vector<std::string> names = base_parameter_names(2);
  for (Eigen::Index k = 0; k < truth.size(); ++k) {
    INFO(names[std::size_t(k)] << ": truth " << truth(k) << ", estimate " << large.p(k) << " ± "
                               << large.standard_error(k));
    CHECK(large.standard_error(k) > 0);
    CHECK(std::abs(large.p(k) - truth(k)) <= 4 * large.standard_error(k));
    CHECK(std::abs(small.p(k) - truth(k)) <= 4 * small.standard_error(k));
    // Four times the samples: half the standard error.
    const double ratio = small.standard_error(k) / large.standard_error(k);
    CHECK(ratio > 1.6);
    CHECK(ratio < 2.5);
  }
  // The residual is the force noise: its RMS over the cart rows (a third of the rows) is sd.
  CHECK(large.residual_rms * std::sqrt(3.0) == doctest::Approx(noise).epsilon(0.1));
}

TEST_CASE("base parameter fit: a held cart cannot tell the links' scale nor the cart's parameters") {
  // input: acceleration, u = ẍ = 0: only the link rows, all of them homogeneous in the links'
  // parameters; m, δ0 and c0 appear in no row.
  const Model<double> model(fit_truth(Input::acceleration));
  std::mt19937 rng(94);
  const BaseParameterFit fit =
      fit_base_parameters(model, samples_of(model, 300, rng, 0.0, false, true));
  const int np = base_parameter_count(2);
  CHECK(fit.rank == np - 4);
  REQUIRE(fit.unidentifiable.size() == 4u);
  // The links' own parameters (the truth with m, δ0, c0 zeroed) are one undetermined direction.
  Eigen::VectorXd links = base_parameters(model);
  links(0) = links(5) = links(8) = 0.0;  // m, delta0, coulomb0 of p = (m, β1, β2, α1, α2, δ0..2, c0..2)
  CHECK(share_in_span(links, fit.unidentifiable) == doctest::Approx(1.0).epsilon(1e-9));
  for (int k : {0, 5, 8})
    CHECK(share_in_span(Eigen::VectorXd::Unit(np, k), fit.unidentifiable) ==
          doctest::Approx(1.0).epsilon(1e-9));
  std::vector<std::string> words;
  for (const Eigen::VectorXd& d : fit.unidentifiable) words.push_back(describe_direction(d, 2));
  CHECK(std::count(words.begin(), words.end(), "1 m") == 1);
}

TEST_CASE("base parameter fit: states at rest say nothing about friction and name it") {
  const Model<double> model(fit_truth(Input::force));
  std::mt19937 rng(95);
  const BaseParameterFit fit = fit_base_parameters(model, samples_of(model, 200, rng, 0.0, true));
  CHECK(fit.rank == 2 * 2 + 1);  // m, β, α
  std::vector<std::string> words;
  for (const Eigen::VectorXd& d : fit.unidentifiable) words.push_back(describe_direction(d, 2));
  std::sort(words.begin(), words.end());
  CHECK(words == std::vector<std::string>{"1 coulomb0", "1 coulomb1", "1 coulomb2", "1 delta0",
                                          "1 delta1", "1 delta2"});
  // The rest is determined exactly; the friction stays at the prior (here the truth's values).
  IPEND_CHECK_CLOSE(fit.p, base_parameters(model), 1e-10, 1e-9);
}

TEST_CASE("base parameter fit: bad input throws naming the argument") {
  const Model<double> model(fit_truth(Input::force));
  std::mt19937 rng(96);
  std::vector<DynamicsSample> samples = samples_of(model, 3, rng);
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, {}), doctest::Contains("samples"), InvalidArgument);
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, samples, Eigen::VectorXd::Ones(3)),
                       doctest::Contains("p0"), InvalidArgument);
  BaseParameterFitOptions o;
  o.row_weights = -Eigen::VectorXd::Ones(3);
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, samples, Eigen::VectorXd(), o),
                       doctest::Contains("row_weights"), InvalidArgument);
  o = {};
  o.rank_tolerance = 0;
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, samples, Eigen::VectorXd(), o),
                       doctest::Contains("rank_tolerance"), InvalidArgument);
  std::vector<DynamicsSample> bad = samples;
  bad[1].u = std::nan("");
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, bad), doctest::Contains("samples[1].u"),
                       InvalidArgument);
  bad = samples;
  bad[0].q = Eigen::VectorXd::Zero(2);
  CHECK_THROWS_WITH_AS(fit_base_parameters(model, bad), doctest::Contains("q"), InvalidArgument);
  Description d = fit_truth(Input::force);
  d.simplified = true;
  CHECK_THROWS_WITH_AS(fit_base_parameters(Model<double>(d), samples),
                       doctest::Contains("simplified"), InvalidArgument);
}
