// SPDX-License-Identifier: MIT
#pragma once

/// The rig's sensors (docs/ESTIMATION.md): y = Q(C z + σ ξ), the measured entries of z = (q, v)
/// with Gaussian noise of standard deviations σ (ξ ~ N(0, I), seeded), then the positions
/// quantized like encoders to the nearest count: Q(x) = δ round(x/δ), δ = 1/(counts per metre)
/// for the cart, 2π/(counts per revolution) for the angles (rates are not quantized).

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ipend/core/check.hpp"

namespace ipend {

struct SensorSpec {
  std::vector<int> measured;  ///< indices into z = (q, v), e.g. {0, 1} for x and θ_1
  Eigen::VectorXd noise;      ///< standard deviations σ ≥ 0, one per measured entry (empty: none)
  double counts_per_meter = 0.0;       ///< cart encoder (0: not quantized)
  double counts_per_revolution = 0.0;  ///< angle encoders (0: not quantized)
  std::uint64_t seed = 1;              ///< of the noise (std::mt19937_64)
};

/// A sensor of a `links`-link model. measure() allocates nothing.
class Sensor {
 public:
  /// Throws InvalidArgument naming the field: an index outside z or repeated, no index, a noise
  /// of the wrong size, negative or non-finite, a count that is negative or non-finite.
  Sensor(const SensorSpec& spec, int links) : spec_(spec), rng_(spec.seed), links_(links) {
    const int nz = 2 * links + 2;
    detail::require_state_indices("measured", spec.measured, nz);
    const Eigen::Index m = static_cast<Eigen::Index>(spec.measured.size());
    if (spec.noise.size() != 0) {
      detail::require_vector("noise", spec.noise, m);
      for (Eigen::Index k = 0; k < m; ++k)
        if (spec.noise(k) < 0)
          detail::fail("noise", "entry " + std::to_string(k) + " must be >= 0 (a standard deviation), got " +
                                    format_number(spec.noise(k)));
    }
    for (const auto& [name, value] : {std::pair<const char*, double>{"counts_per_meter", spec.counts_per_meter},
                                      std::pair<const char*, double>{"counts_per_revolution",
                                                                     spec.counts_per_revolution}})
      if (!(value >= 0) || !std::isfinite(value))
        detail::fail(name, "must be >= 0 and finite (0: no quantization), got " + format_number(value));
    y_.resize(m);
    step_.resize(m);
    for (Eigen::Index k = 0; k < m; ++k) {
      const int i = spec.measured[static_cast<std::size_t>(k)];
      const double counts = i == 0 ? spec.counts_per_meter : spec.counts_per_revolution;
      step_(k) = i > links || counts == 0 ? 0.0 : (i == 0 ? 1.0 : 6.283185307179586) / counts;
    }
  }

  /// y of the state z (2n + 2 entries); the noise draws advance the generator.
  const Eigen::VectorXd& measure(const Eigen::Ref<const Eigen::VectorXd>& z) {
    detail::require_vector("z", z, 2 * links_ + 2);
    for (Eigen::Index k = 0; k < y_.size(); ++k) {
      double value = z(spec_.measured[static_cast<std::size_t>(k)]);
      if (spec_.noise.size() != 0 && spec_.noise(k) > 0) value += spec_.noise(k) * gauss_(rng_);
      // + 0.0: a reading rounded to zero from below is 0, not -0.
      y_(k) = step_(k) > 0 ? step_(k) * std::round(value / step_(k)) + 0.0 : value;
    }
    return y_;
  }

  const SensorSpec& spec() const { return spec_; }
  /// The quantization step δ of each output (0: none).
  const Eigen::VectorXd& resolution() const { return step_; }
  /// The variance of each output's error, σ² + δ²/12 (noise plus a uniform rounding error): the
  /// R a filter of this sensor assumes by default.
  Eigen::VectorXd error_variance() const {
    Eigen::VectorXd r = step_.array().square() / 12.0;
    if (spec_.noise.size() != 0) r += spec_.noise.array().square().matrix();
    return r;
  }

 private:
  SensorSpec spec_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_;
  int links_;
  Eigen::VectorXd y_, step_;
};

}  // namespace ipend
