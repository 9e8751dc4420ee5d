// SPDX-License-Identifier: MIT
#pragma once

/// The time grid of sampled runs: sample times t0 + k·dt on the decimal grid, and how many
/// intervals or equal steps cover a span. simulate.hpp (samples, sampled controllers, fixed-step
/// rk4) and control/closed_loops.hpp (the sweeps' closed loops) share these rules, so the two
/// put their controller samples and their RK4 steps at the same times.

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace ipend {

/// t0 + k·dt on the decimal grid: when t0 and dt are short decimals m0/10^e and m/10^e as read
/// (e ≤ 15, integers below 2^53), the double nearest (m0 + k·m)/10^e, so sample 3 of dt = 0.1
/// is 0.3 and not 0.30000000000000004; otherwise t0 + k·dt.
inline double grid_time(double t0, std::size_t k, double dt) {
  constexpr double exact = 9007199254740992.0;  // 2^53
  double scale = 1.0;
  for (int e = 0; e <= 15; ++e, scale *= 10.0) {
    const double m = std::round(dt * scale), m0 = std::round(t0 * scale);
    if (m / scale == dt && m0 / scale == t0 && std::abs(m) < exact && std::abs(m0) < exact) {
      const double km = static_cast<double>(k) * m;
      if (km < exact && std::abs(m0 + km) < exact) return (m0 + km) / scale;
      break;
    }
  }
  return t0 + static_cast<double>(k) * dt;
}

/// The number of pieces of length at most `piece` (to 1e-12 relative) that cover `span`, at
/// least 1: ⌈span/piece⌉, so a span of 0.01 is 10 steps of 1e-3 and not 11. The sampled
/// controller's intervals (piece = the period, the last one shortened) and rk4's equal steps
/// (span/pieces each).
inline long grid_pieces(double span, double piece) {
  return std::max(1L, std::lround(std::ceil(span / piece * (1.0 - 1e-12))));
}

}  // namespace ipend
