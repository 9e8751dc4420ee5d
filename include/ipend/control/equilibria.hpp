// SPDX-License-Identifier: MIT
#pragma once

/// The 2^n rest equilibria of the cart-pendulum (each link straight up or down, v = 0, F = 0),
/// named and classified by the eigenvalues of their linearization (docs/CONTROL.md). Eigen only.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/control/linearize.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// One equilibrium (q*, v = 0, u = 0) and the eigenvalues of A there.
template <typename Scalar = double>
struct Equilibrium {
  std::string name;      ///< "upright", "downward", or per link from the cart: "up-down"
  std::vector<bool> up;  ///< up[i]: link i+1 points straight up (φ = 0), else down (φ = π)
  VectorX<Scalar> q;     ///< (x = 0, θ_1..θ_n) in the model's frame, angles in (−π, π]
  Eigen::Matrix<std::complex<Scalar>, Eigen::Dynamic, 1> eigenvalues;  ///< of A, by real part
  int unstable_modes = 0;  ///< eigenvalues with Re λ > tolerance
  int marginal_modes = 0;  ///< eigenvalues with |Re λ| ≤ tolerance (always ≥ 1: the cart x)
  bool stable = false;     ///< no unstable mode (the cart position is neutral, see docs)
  Scalar tolerance{0};     ///< 1e-7 · max(1, max |λ|)
};

/// "upright" (all up), "downward" (all down), else "up"/"down" per link joined by '-' from the
/// cart outward, e.g. "up-down" (link 1 up, link 2 down).
inline std::string equilibrium_name(const std::vector<bool>& up) {
  if (up.empty()) detail::fail("up", "must list at least one link, got none");
  if (std::all_of(up.begin(), up.end(), [](bool b) { return b; })) return "upright";
  if (std::none_of(up.begin(), up.end(), [](bool b) { return b; })) return "downward";
  std::string s;
  for (bool b : up) s += (s.empty() ? "" : "-") + std::string(b ? "up" : "down");
  return s;
}

/// Inverse of equilibrium_name for n links: "upright", "downward", or n dash-separated words
/// "up"/"down" ("up-up" is also upright). Throws InvalidArgument naming `field` otherwise.
inline std::vector<bool> parse_equilibrium_name(const std::string& name, int links,
                                                const std::string& field = "equilibrium") {
  if (name == "upright") return std::vector<bool>(static_cast<std::size_t>(links), true);
  if (name == "downward") return std::vector<bool>(static_cast<std::size_t>(links), false);
  std::vector<bool> up;
  std::size_t start = 0;
  while (true) {
    const std::size_t dash = name.find('-', start);
    const std::string word = name.substr(start, dash == std::string::npos ? dash : dash - start);
    if (word == "up")
      up.push_back(true);
    else if (word == "down")
      up.push_back(false);
    else  // the name quoted as shown(): a newline in --at must not break the one-line error
      detail::fail(field, "unknown equilibrium '" + detail::shown(name) +
                              "' (expected upright, downward, or up/down per link like up-down)");
    if (dash == std::string::npos) break;
    start = dash + 1;
  }
  if (static_cast<int>(up.size()) != links)
    detail::fail(field, "'" + detail::shown(name) + "' names " + std::to_string(up.size()) +
                            " links, the model has " + std::to_string(links));
  return up;
}

/// The user coordinates of an equilibrium: x = 0 and the angles that put link i at φ_i = 0 (up)
/// or π (down): absolute angles θ_i = s(φ_i − φ_ref), relative θ_i = s(φ_i − φ_{i−1}), wrapped
/// into (−π, π] (docs/MODEL.md §2, §6: e.g. bottom/cw upright θ = π, downward θ = 0).
template <typename Scalar, int N>
VectorX<Scalar> equilibrium_state(const Model<Scalar, N>& model, const std::vector<bool>& up) {
  const int n = model.links();
  if (static_cast<int>(up.size()) != n)
    detail::fail("up",
                 "expected " + std::to_string(n) + " entries, got " + std::to_string(up.size()));
  const Scalar pi = Scalar(EIGEN_PI);
  const Scalar ref = Scalar(EIGEN_PI / 2) * Scalar(model.quarter());
  VectorX<Scalar> q = VectorX<Scalar>::Zero(n + 1);
  Scalar prev = ref;
  for (int i = 1; i <= n; ++i) {
    const Scalar phi = up[static_cast<std::size_t>(i - 1)] ? Scalar(0) : pi;
    q(i) = wrap_angle(Scalar(model.sign() * (phi - prev)));
    if (!model.uses_absolute_angles()) prev = phi;
  }
  return q;
}

/// Classifies the linearization at an equilibrium: eigenvalues of A sorted by descending real
/// part, the count of unstable (Re λ > tol) and marginal (|Re λ| ≤ tol) modes, tol =
/// 1e-7·max(1, max|λ|) unless `tolerance` > 0 is given.
template <typename Scalar, int N>
Equilibrium<Scalar> equilibrium(const Model<Scalar, N>& model, const std::vector<bool>& up,
                                double tolerance = 0.0) {
  Equilibrium<Scalar> e;
  e.q = equilibrium_state(model, up);
  e.up = up;
  e.name = equilibrium_name(up);
  const Linearization<Scalar> lin = linearize(model, e.q);
  const Eigen::EigenSolver<MatrixX<Scalar>> es(lin.A, false);
  if (es.info() != Eigen::Success)
    detail::fail("equilibrium", "eigenvalue solver did not converge");
  e.eigenvalues = es.eigenvalues();
  std::sort(e.eigenvalues.data(), e.eigenvalues.data() + e.eigenvalues.size(),
            [](const std::complex<Scalar>& a, const std::complex<Scalar>& b) {
              return a.real() != b.real() ? a.real() > b.real() : a.imag() > b.imag();
            });
  Scalar scale(1);
  for (Eigen::Index i = 0; i < e.eigenvalues.size(); ++i)
    scale = std::max(scale, Scalar(std::abs(e.eigenvalues(i))));
  e.tolerance = tolerance > 0 ? Scalar(tolerance) : Scalar(1e-7) * scale;
  for (Eigen::Index i = 0; i < e.eigenvalues.size(); ++i) {
    const Scalar re = e.eigenvalues(i).real();
    if (re > e.tolerance)
      ++e.unstable_modes;
    else if (re >= -e.tolerance)
      ++e.marginal_modes;
  }
  e.stable = e.unstable_modes == 0;
  return e;
}

/// The equilibrium named "upright", "downward", "up-down", … (see parse_equilibrium_name).
template <typename Scalar, int N>
Equilibrium<Scalar> equilibrium(const Model<Scalar, N>& model, const std::string& name,
                                double tolerance = 0.0) {
  return equilibrium(model, parse_equilibrium_name(name, model.links()), tolerance);
}

/// All 2^n equilibria, upright first and downward last: entry k has link i+1 down iff bit i of
/// k is set. Throws InvalidArgument for n > max_links (2^n grows fast; use equilibrium()).
template <typename Scalar, int N>
std::vector<Equilibrium<Scalar>> equilibria(const Model<Scalar, N>& model, int max_links = 12,
                                            double tolerance = 0.0) {
  const int n = model.links();
  if (n > max_links)
    detail::fail("links", "enumerating 2^n equilibria is limited to n <= " +
                              std::to_string(max_links) + ", got " + std::to_string(n));
  std::vector<Equilibrium<Scalar>> all;
  const unsigned long count = 1ul << n;
  all.reserve(count);
  for (unsigned long k = 0; k < count; ++k) {
    std::vector<bool> up(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) up[static_cast<std::size_t>(i)] = !((k >> i) & 1ul);
    all.push_back(equilibrium(model, up, tolerance));
  }
  return all;
}

}  // namespace ipend
