// SPDX-License-Identifier: MIT
#pragma once
// An independent statement of docs/MODEL.md §1–§4 for the tests: the absolute angles, the CoG and
// weight positions and velocities, and T, V, D written straight from the definitions, with no
// spatial algebra and no code shared with the library. Every autodiff sub-expression is
// evaluated to S before it meets another: Eigen's AutoDiffScalar cannot add two unevaluated
// expressions when only one of them carries derivatives.

#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>
#include <ipend/model/description.hpp>

namespace ipend::test {

/// J_w of docs/MODEL.md §3's table, written out again here.
inline double table_inertia(const WeightSpec& w) {
  const double m = w.mass, r = w.radius;
  switch (w.shape) {
    case Shape::sphere: return 2.0 / 5.0 * m * r * r;
    case Shape::cylinder: return w.axis == Axis::normal ? m * r * r / 2.0 : m * (3 * r * r + w.height * w.height) / 12.0;
    case Shape::ring: return m * (w.inner_radius * w.inner_radius + w.outer_radius * w.outer_radius) / 2.0;
    case Shape::custom: return w.inertia;
    default: return 0.0;
  }
}

template <typename S>
struct Lagrangian {
  const Description& d;

  /// φ_i and φ̇_i from user coordinates.
  template <typename VQ, typename VV>
  void angles(const VQ& q, const VV& v, Eigen::Matrix<S, Eigen::Dynamic, 1>& phi,
              Eigen::Matrix<S, Eigen::Dynamic, 1>& dphi) const {
    const int n = static_cast<int>(d.links.size());
    const double ref = d.frame.reference == Reference::top      ? 0.0
                       : d.frame.reference == Reference::right  ? M_PI / 2
                       : d.frame.reference == Reference::bottom ? M_PI
                                                                : -M_PI / 2;
    const double s = d.frame.direction == Direction::cw ? 1.0 : -1.0;
    phi.resize(n);
    dphi.resize(n);
    for (int i = 0; i < n; ++i) {
      const bool from_ref = d.angles == Angles::absolute || i == 0;
      phi(i) = (from_ref ? S(ref) : S(phi(i - 1))) + s * S(q(i + 1));
      dphi(i) = (from_ref ? S(0) : S(dphi(i - 1))) + s * S(v(i + 1));
    }
  }

  /// T and V of docs/MODEL.md §4.
  template <typename VQ, typename VV>
  void energies(const VQ& q, const VV& v, S& T, S& V) const {
    using std::cos;
    using std::sin;
    Eigen::Matrix<S, Eigen::Dynamic, 1> phi, dphi;
    angles(q, v, phi, dphi);
    S px = S(q(0)), py = S(0), vx = S(v(0)), vy = S(0);
    T = 0.5 * d.cart.mass * S(vx * vx);
    V = S(0);
    for (std::size_t i = 0; i < d.links.size(); ++i) {
      const LinkSpec& l = d.links[i];
      const double c = l.com ? *l.com : l.length / 2, J = l.inertia ? *l.inertia : l.mass * l.length * l.length / 12;
      const S ex = sin(phi(i)), ey = cos(phi(i)), dex = ey * dphi(i), dey = -ex * dphi(i);
      auto body = [&](double m, double r, double Jb) {
        const S bx = vx + r * dex, by = vy + r * dey;
        const S translation = 0.5 * m * S(bx * bx + by * by), rotation = 0.5 * Jb * S(dphi(i) * dphi(i));
        T += S(translation + rotation);
        V += S(m * d.gravity * (py + r * ey));
      };
      body(l.mass, c, J);
      if (l.weight.shape != Shape::none)
        body(l.weight.mass, l.weight.position ? *l.weight.position : l.length, table_inertia(l.weight));
      px += S(l.length * ex);
      py += S(l.length * ey);
      vx += S(l.length * dex);
      vy += S(l.length * dey);
    }
  }

  /// Dissipation function D of docs/MODEL.md §4 (zero in the simplified model): per joint
  /// ½ δ ω² + c v_c ln cosh(ω / v_c), whose ω-derivative is the friction force δ ω + c tanh(ω / v_c).
  template <typename VQ, typename VV>
  S dissipation(const VQ& q, const VV& v) const {
    using std::cosh;
    using std::log;
    if (d.simplified) return S(0);
    Eigen::Matrix<S, Eigen::Dynamic, 1> phi, dphi;
    angles(q, v, phi, dphi);
    const double vc = d.coulomb_velocity;
    const auto joint = [&](double delta, double c, const S& w) {
      const S viscous = 0.5 * delta * S(w * w);
      return c == 0.0 ? viscous : S(viscous + S(c * vc * S(log(S(cosh(S(w / vc)))))));
    };
    S D = joint(d.cart.damping, d.cart.coulomb, S(v(0)));
    for (std::size_t i = 0; i < d.links.size(); ++i) {
      const S w = (d.friction == Friction::absolute || i == 0) ? S(dphi(i)) : S(dphi(i) - dphi(i - 1));
      D += joint(d.links[i].damping, d.links[i].coulomb, w);
    }
    return D;
  }
};

}  // namespace ipend::test
