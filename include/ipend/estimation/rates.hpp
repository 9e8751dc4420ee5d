// SPDX-License-Identifier: MIT
#pragma once

/// Rates and accelerations of sampled positions (encoders record q, identification needs q̇ and
/// q̈): the local-polynomial (Savitzky–Golay) estimate. At every sample t_i the cubic
///   y(t) ≈ c₀ + c₁ τ + c₂ τ² + c₃ τ³,   τ = (t − t_i) / h,
/// is fitted by least squares to the samples with |t_j − t_i| ≤ h (h the half-width), and
///   ẏ(t_i) = c₁ / h,   ÿ(t_i) = 2 c₂ / h².
/// Sampling need not be uniform. Samples closer than h to either end of the record have no
/// symmetric window and get no estimate (`first`, `last` bound the estimated ones). The fit
/// is a linear filter; at the median sample interval its bandwidth is the lowest frequency f at
/// which the filter's gain falls to 1/√2 of the exact derivative's (2πf for ẏ, (2πf)² for ÿ):
/// rate_filter_bandwidth() computes it from the filter's own weights.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ipend/core/check.hpp"

namespace ipend {

/// The estimated derivatives of the columns of a sampled signal: rate and acceleration hold one
/// row per sample (rows first … last are estimated; the others are zero) and one column per
/// signal.
struct RateEstimate {
  Eigen::MatrixXd rate, acceleration;
  int first = 0, last = -1;
};

namespace detail {

/// The weights w_j of the cubic fit's c₁ and c₂ over the window offsets τ_j: c = (ΦᵀΦ)⁻¹Φᵀ y.
inline Eigen::MatrixXd cubic_fit_weights(const Eigen::VectorXd& tau) {
  Eigen::MatrixXd Phi(tau.size(), 4);
  for (Eigen::Index j = 0; j < tau.size(); ++j) {
    Phi(j, 0) = 1.0;
    Phi(j, 1) = tau(j);
    Phi(j, 2) = tau(j) * tau(j);
    Phi(j, 3) = tau(j) * tau(j) * tau(j);
  }
  const Eigen::Matrix4d normal = Phi.transpose() * Phi;
  return normal.ldlt().solve(Phi.transpose());  // 4 × window
}

}  // namespace detail

/// The cubic local-polynomial estimate of ẏ and ÿ for every column of y (one row per sample at
/// the strictly increasing times t). Throws InvalidArgument naming the argument unless t has
/// y's rows, half_width > 0, and at least one sample has a window of ≥ 3 samples on each side.
inline RateEstimate estimate_rates(const std::vector<double>& t, const Eigen::MatrixXd& y,
                                   double half_width) {
  const Eigen::Index samples = static_cast<Eigen::Index>(t.size());
  if (y.rows() != samples)
    detail::fail("y", "must have one row per time (" + std::to_string(samples) + "), got " +
                          std::to_string(y.rows()));
  if (!(half_width > 0.0) || !std::isfinite(half_width))
    detail::fail("half_width", "must be finite and > 0 s, got " + format_number(half_width));
  RateEstimate r;
  r.rate = Eigen::MatrixXd::Zero(samples, y.cols());
  r.acceleration = Eigen::MatrixXd::Zero(samples, y.cols());
  r.first = -1;
  Eigen::Index lo = 0, hi = 0;
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double ti = t[static_cast<std::size_t>(i)];
    if (ti - t.front() < half_width * (1.0 - 1e-9) || t.back() - ti < half_width * (1.0 - 1e-9)) continue;
    // The window |t_j − t_i| ≤ h, with a relative slack of 1e-9 so that uniform samples at
    // multiples of h/k fall in it despite the rounding of t.
    const double reach = half_width * (1.0 + 1e-9);
    while (ti - t[static_cast<std::size_t>(lo)] > reach) ++lo;
    while (hi + 1 < samples && t[static_cast<std::size_t>(hi + 1)] - ti <= reach) ++hi;
    if (i - lo < 3 || hi - i < 3) continue;
    Eigen::VectorXd tau(hi - lo + 1);
    for (Eigen::Index j = lo; j <= hi; ++j) tau(j - lo) = (t[static_cast<std::size_t>(j)] - ti) / half_width;
    const Eigen::MatrixXd w = detail::cubic_fit_weights(tau);
    const Eigen::MatrixXd c = w.middleRows(1, 2) * y.middleRows(lo, hi - lo + 1);
    r.rate.row(i) = c.row(0) / half_width;
    r.acceleration.row(i) = 2.0 * c.row(1) / (half_width * half_width);
    if (r.first < 0) r.first = static_cast<int>(i);
    r.last = static_cast<int>(i);
  }
  if (r.first < 0)
    detail::fail("half_width", format_number(half_width) + " s leaves no sample with 3 samples and " +
                                   format_number(half_width) + " s of record on each side");
  return r;
}

/// The bandwidths [Hz] of estimate_rates at a uniform sample interval dt [s]: rate and acceleration
/// filter, each the lowest frequency at which its gain is 1/√2 of the exact derivative's (the
/// Nyquist frequency 1 / (2 dt) when it never falls that far).
struct RateBandwidth {
  double rate = 0.0, acceleration = 0.0;
};

inline RateBandwidth rate_filter_bandwidth(double dt, double half_width) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    detail::fail("dt", "must be finite and > 0 s, got " + format_number(dt));
  const int k = static_cast<int>(std::floor(half_width / dt + 1e-9));
  if (k < 3)
    detail::fail("half_width", "must span at least 3 samples of " + format_number(dt) + " s, got " +
                                   format_number(half_width) + " s");
  Eigen::VectorXd tau(2 * k + 1);
  for (int j = -k; j <= k; ++j) tau(j + k) = j * dt / half_width;
  const Eigen::MatrixXd w = detail::cubic_fit_weights(tau);
  const double pi = 3.14159265358979323846, nyquist = 0.5 / dt;
  RateBandwidth b{nyquist, nyquist};
  bool rate_found = false, acceleration_found = false;
  const int steps = 20000;
  for (int s = 1; s <= steps && !(rate_found && acceleration_found); ++s) {
    const double f = nyquist * s / steps, omega = 2.0 * pi * f;
    // Antisymmetric weights give i Σ w_j sin(ω j dt); symmetric ones Σ w_j cos(ω j dt).
    double rate_gain = 0.0, acceleration_gain = 0.0;
    for (int j = -k; j <= k; ++j) {
      rate_gain += w(1, j + k) * std::sin(omega * j * dt);
      acceleration_gain += w(2, j + k) * std::cos(omega * j * dt);
    }
    rate_gain = std::abs(rate_gain / half_width) / omega;
    acceleration_gain = std::abs(2.0 * acceleration_gain / (half_width * half_width)) / (omega * omega);
    if (!rate_found && rate_gain < std::sqrt(0.5)) {
      b.rate = f;
      rate_found = true;
    }
    if (!acceleration_found && acceleration_gain < std::sqrt(0.5)) {
      b.acceleration = f;
      acceleration_found = true;
    }
  }
  return b;
}

}  // namespace ipend
