// SPDX-License-Identifier: MIT
// The friction law of model/friction.hpp against the Rayleigh function written out by hand here:
// D(v) = ½ δ_0 ẋ² + ½ Σ_j δ_j ω_j², ω_j = φ̇_j (absolute friction) or φ̇_j − φ̇_{j−1} (relative),
// with φ̇_j = s θ̇_j (absolute angles) or s Σ_{k≤j} θ̇_k (relative). Its gradient ∂D/∂v (central
// differences, exact for a quadratic up to rounding) is the friction part of h(q, v) in every
// algorithm, and vᵀ ∂D/∂v = 2D is friction_power.
#include <ipend/model/friction.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// D(v) of a description, from the definitions above (no library code).
double rayleigh(const Description& d, const Eigen::VectorXd& v) {
  const int n = static_cast<int>(d.links.size());
  const double s = d.frame.direction == Direction::cw ? 1.0 : -1.0;
  double D = 0.5 * d.cart.damping * v(0) * v(0), phi_prev = 0, sum = 0;
  for (int j = 1; j <= n; ++j) {
    sum += v(j);
    const double phi = s * (d.angles == Angles::absolute ? v(j) : sum);
    const double omega = d.friction == Friction::absolute ? phi : phi - phi_prev;
    D += 0.5 * d.links[static_cast<std::size_t>(j - 1)].damping * omega * omega;
    phi_prev = phi;
  }
  return D;
}

Eigen::VectorXd rayleigh_gradient(const Description& d, const Eigen::VectorXd& v) {
  Eigen::VectorXd g(v.size());
  const double step = 1e-3;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    Eigen::VectorXd a = v, b = v;
    a(i) += step;
    b(i) -= step;
    g(i) = (rayleigh(d, a) - rayleigh(d, b)) / (2 * step);
  }
  return g;
}

}  // namespace

TEST_CASE("friction: the law of one joint is the Rayleigh function's derivative") {
  Description d = chain(3, 5);
  const Model<double> model(d);
  for (int j = 0; j <= 3; ++j) {
    const double delta = j == 0 ? d.cart.damping : d.links[static_cast<std::size_t>(j - 1)].damping;
    for (double omega : {-2.5, -1e-3, 0.0, 0.7, 40.0}) {
      // Q = ∂(½ δ ω²)/∂ω = δ ω; ∂Q/∂ω = δ.
      CHECK(friction_force(model, j, omega) == doctest::Approx(delta * omega).epsilon(1e-15));
      CHECK(friction_slope(model, j, omega) == doctest::Approx(delta).epsilon(1e-15));
    }
  }
}

TEST_CASE("friction: the friction part of h is the gradient of D in every option and algorithm") {
  std::mt19937 rng(11);
  int checked = 0;
  for (int n : {1, 2, 3, 6}) {
    // Combinations 0 … 31: frames × angles × friction, not simplified (the simplified model has
    // no friction, docs/MODEL.md §5), force input.
    for (int combo = 0; combo < 32; ++combo) {
      Description d = option_combination(n, combo, 3u + static_cast<unsigned>(n), {});
      REQUIRE(!d.simplified);
      Description frictionless = d;
      frictionless.cart.damping = 0;
      for (LinkSpec& l : frictionless.links) l.damping = 0;
      const Model<double> model(d), bare(frictionless);
      Data<double> data(model), bare_data(bare);
      const Eigen::VectorXd q = random_vector(n + 1, 2.0, rng), v = random_vector(n + 1, 3.0, rng);
      const Eigen::VectorXd expected = rayleigh_gradient(d, v);
      const Eigen::VectorXd lagrangian =
          bias_forces(model, data, q, v) - bias_forces(bare, bare_data, q, v);
      const Eigen::VectorXd newton_euler =
          bias_forces_rnea(model, data, q, v) - bias_forces_rnea(bare, bare_data, q, v);
      INFO("n = " << n << ", combo " << combo);
      CHECK(worst(lagrangian, expected, 1e-9, 1e-7) <= 1.0);
      CHECK(worst(newton_euler, expected, 1e-9, 1e-7) <= 1.0);
      // 2D = vᵀ ∂D/∂v for a quadratic D.
      CHECK(friction_power(model, v) == doctest::Approx(2 * rayleigh(d, v)).epsilon(1e-12));
      ++checked;
    }
  }
  CHECK(checked == 128);
}
