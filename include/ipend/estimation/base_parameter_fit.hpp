// SPDX-License-Identifier: MIT
#pragma once

/// Equation-error least squares of the base parameters (the first step of identification): with
/// the regressor of algorithm/regressor.hpp, every recorded sample (q, q̇, q̈, u) gives n + 1
/// linear equations Y(q, q̇, q̈) p = Q, Q = (F, 0, …, 0) (force input), and the link rows only for
/// the acceleration input (the cart force is not measured). Stacked, A p = b is solved for the
/// deviation from a prior p₀ in the directions the data determine:
///   scale the columns of A to unit norm (D), eigen-decompose (AD)ᵀ(AD) = V Λ Vᵀ, keep the
///   directions with λ_k > rank_tolerance · λ_max, p = p₀ + D V_r Λ_r⁻¹ V_rᵀ D Aᵀ(b − A p₀);
/// the other directions keep p₀ and are reported as unidentifiable, each as a unit vector in
/// p. Standard errors from σ² = |b − A p|² / (rows − rank) and Cov = σ² D V_r Λ_r⁻¹ V_rᵀ D.
/// The rows are weighted as given (row_weights, one per coordinate; default 1): the residual is
/// a force in N and torques in N·m. Gravity, the lengths and v_c are the model's, not fitted.
/// A is held whole: (n + 1)(4n + 3) doubles a sample, 2.6 MB for 10 000 samples of a double
/// pendulum.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "ipend/algorithm/regressor.hpp"
#include "ipend/core/check.hpp"
#include "ipend/core/types.hpp"

namespace ipend {

/// One recorded instant: the state (q, q̇), the acceleration q̈ and the input u.
struct DynamicsSample {
  Eigen::VectorXd q, v, qdd;
  double u = 0.0;
};

struct BaseParameterFitOptions {
  /// Relative eigenvalue below which a direction counts as not determined by the data.
  double rank_tolerance = 1e-10;
  /// One weight per coordinate row (n + 1), or empty for all 1.
  Eigen::VectorXd row_weights;
};

struct BaseParameterFit {
  /// The estimate, the prior in the undetermined directions.
  Eigen::VectorXd p;
  /// Standard error of every entry of p (0 where only undetermined directions reach it).
  Eigen::VectorXd standard_error;
  /// Number of directions the data determine, of base_parameter_count(n).
  int rank = 0;
  /// Unit vectors in p of the directions held at the prior.
  std::vector<Eigen::VectorXd> unidentifiable;
  /// Rows used and the weighted residual RMS over them.
  int rows = 0;
  double residual_rms = 0.0;
};

/// The names of p's entries: m, beta1…betaN, alpha1…alphaN, delta0…deltaN, coulomb0…coulombN.
inline std::vector<std::string> base_parameter_names(int links) {
  std::vector<std::string> r{"m"};
  for (const char* base : {"beta", "alpha"})
    for (int j = 1; j <= links; ++j) r.push_back(base + std::to_string(j));
  for (const char* base : {"delta", "coulomb"})
    for (int j = 0; j <= links; ++j) r.push_back(base + std::to_string(j));
  return r;
}

/// A direction of p in words, its largest components first ("0.707 beta1 - 0.707 alpha1").
inline std::string describe_direction(const Eigen::VectorXd& direction, int links) {
  const std::vector<std::string> names = base_parameter_names(links);
  std::vector<int> order(static_cast<std::size_t>(direction.size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(direction(a)) > std::abs(direction(b)); });
  std::string r;
  for (int i : order) {
    const double c = direction(i);
    if (std::abs(c) < 1e-3) break;
    const std::string number = format_number(std::round(std::abs(c) * 1000) / 1000);
    r += (r.empty() ? (c < 0 ? "-" : "") : (c < 0 ? " - " : " + ")) + number + " " +
         names[static_cast<std::size_t>(i)];
  }
  return r;
}

/// The equation-error fit of `samples` (at least one; each of the model's sizes, finite), from
/// the prior p0 (default: the model's own base parameters). Throws InvalidArgument naming the
/// argument for bad input; the simplified model has no regressor form.
inline BaseParameterFit fit_base_parameters(const Model<double>& model,
                                            const std::vector<DynamicsSample>& samples,
                                            const Eigen::VectorXd& p0_given = Eigen::VectorXd(),
                                            const BaseParameterFitOptions& options = {}) {
  const int n = model.links(), nv = n + 1, np = base_parameter_count(n);
  if (samples.empty()) detail::fail("samples", "must hold at least 1 sample, got 0");
  const Eigen::VectorXd p0 = p0_given.size() == 0 ? base_parameters(model) : p0_given;
  detail::require_vector("p0", p0, np);
  Eigen::VectorXd weights = options.row_weights;
  if (weights.size() == 0) weights = Eigen::VectorXd::Ones(nv);
  detail::require_vector("row_weights", weights, nv);
  if (!(weights.array() >= 0.0).all()) detail::fail("row_weights", "must be >= 0");
  if (!(options.rank_tolerance > 0.0 && options.rank_tolerance < 1.0))
    detail::fail("rank_tolerance", "must be in (0, 1), got " + format_number(options.rank_tolerance));
  // The weighted rows A p = b, stacked once: every row of Y for the force input, the link rows
  // only for the acceleration input.
  const int first = model.input() == Input::force ? 0 : 1, per_sample = nv - first;
  const int rows = per_sample * static_cast<int>(samples.size());
  Data<double> data(model);
  Eigen::MatrixXd Y(nv, np), A(rows, np);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const DynamicsSample& x = samples[s];
    if (!std::isfinite(x.u)) detail::fail("samples[" + std::to_string(s) + "].u", "must be finite");
    regressor(model, data, x.q, x.v, x.qdd, Y);
    const int at = per_sample * static_cast<int>(s);
    A.middleRows(at, per_sample) = weights.tail(per_sample).asDiagonal() * Y.bottomRows(per_sample);
    if (first == 0) b(at) = weights(0) * x.u;
  }
  const Eigen::MatrixXd AtA = A.transpose() * A;
  // Column scaling, the eigen-decomposition, the determined directions.
  Eigen::VectorXd D(np);
  for (int k = 0; k < np; ++k) D(k) = AtA(k, k) > 0.0 ? 1.0 / std::sqrt(AtA(k, k)) : 1.0;
  const Eigen::MatrixXd scaled = D.asDiagonal() * AtA * D.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const Eigen::MatrixXd& V = eig.eigenvectors();
  const double cutoff = options.rank_tolerance * std::max(lambda.maxCoeff(), 0.0);
  BaseParameterFit fit;
  fit.rows = rows;
  Eigen::MatrixXd pseudo_inverse = Eigen::MatrixXd::Zero(np, np);  // D V_r Λ_r⁻¹ V_rᵀ D
  for (int k = 0; k < np; ++k) {
    if (lambda(k) > cutoff && lambda(k) > 0.0) {
      pseudo_inverse += V.col(k) * V.col(k).transpose() / lambda(k);
      ++fit.rank;
    } else {
      Eigen::VectorXd direction = D.asDiagonal() * V.col(k);
      fit.unidentifiable.push_back(direction / direction.norm());
    }
  }
  pseudo_inverse = D.asDiagonal() * pseudo_inverse * D.asDiagonal();
  fit.p = p0 + pseudo_inverse * (A.transpose() * (b - A * p0));
  const double residual2 = (b - A * fit.p).squaredNorm();
  fit.residual_rms = std::sqrt(residual2 / rows);
  const double sigma2 = rows > fit.rank ? residual2 / (rows - fit.rank) : 0.0;
  fit.standard_error = (sigma2 * pseudo_inverse.diagonal().array()).max(0.0).sqrt();
  return fit;
}

}  // namespace ipend
