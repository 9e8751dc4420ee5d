// SPDX-License-Identifier: MIT
#pragma once

/// Planar spatial algebra (Featherstone, RBDA §2.16), stated once for the whole library.
///
/// A motion vector is m = [ω, vx, vy] and a force vector f = [n, fx, fy]: angular part first,
/// ω and n counterclockwise (about +z, out of the plane), linear part at the frame's origin in
/// the frame's own axes. Our link angles are clockwise, so a revolute joint has S = [−1, 0, 0];
/// the cart's prismatic joint along x has S = [0, 1, 0].

#include <Eigen/Core>

namespace ipend::spatial {

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

/// a·b − c·d and a·b + c·d with each product evaluated first. Eigen's AutoDiffScalar can only
/// give an empty derivative vector (a constant) the size of a sized one when both are plain
/// vectors, not unevaluated expressions; the products below keep every operand a plain Scalar.
template <typename Scalar>
Scalar ab_minus_cd(const Scalar& a, const Scalar& b, const Scalar& c, const Scalar& d) {
  const Scalar ab = a * b, cd = c * d;
  return ab - cd;
}
template <typename Scalar>
Scalar ab_plus_cd(const Scalar& a, const Scalar& b, const Scalar& c, const Scalar& d) {
  const Scalar ab = a * b, cd = c * d;
  return ab + cd;
}

/// Motion cross product v ×: crm(v) = [0 0 0; vy 0 −ω; −vx ω 0].
template <typename Scalar>
Vec3<Scalar> crm(const Vec3<Scalar>& v, const Vec3<Scalar>& m) {
  return Vec3<Scalar>(Scalar(0), ab_minus_cd(v(2), m(0), v(0), m(2)),
                      ab_minus_cd(v(0), m(1), v(1), m(0)));
}

/// Force cross product v ×*: crf(v) = −crm(v)ᵀ = [0 −vy vx; 0 0 −ω; 0 ω 0].
template <typename Scalar>
Vec3<Scalar> crf(const Vec3<Scalar>& v, const Vec3<Scalar>& f) {
  const Scalar wfy = v(0) * f(2);
  return Vec3<Scalar>(ab_minus_cd(v(1), f(2), v(2), f(1)), -wfy, v(0) * f(1));
}

/// Parent-to-child transform of one joint: the child frame sits at (0, L) of the parent frame
/// (the parent's far pivot; L = 0 for link 1 on the cart) and is turned clockwise by ψ.
/// With c = cos ψ, s = sin ψ:  X = [1 0 0; −cL c −s; −sL s c]  (RBDA plnr(−ψ, (0, L))).
template <typename Scalar>
struct JointTransform {
  Scalar c{1}, s{0}, L{0};

  /// X m: motion from parent to child coordinates.
  Vec3<Scalar> apply(const Vec3<Scalar>& m) const {
    const Scalar Lw = L * m(0), vx = m(1) - Lw;
    return Vec3<Scalar>(m(0), ab_minus_cd(c, vx, s, m(2)), ab_plus_cd(s, vx, c, m(2)));
  }
  /// Xᵀ f: force from child to parent coordinates.
  Vec3<Scalar> apply_transpose(const Vec3<Scalar>& f) const {
    const Scalar fx = ab_plus_cd(c, f(1), s, f(2)), Lfx = L * fx;
    return Vec3<Scalar>(f(0) - Lfx, fx, ab_minus_cd(c, f(2), s, f(1)));
  }
  Mat3<Scalar> matrix() const {
    Mat3<Scalar> X;
    X << Scalar(1), Scalar(0), Scalar(0), -c * L, c, -s, -s * L, s, c;
    return X;
  }
};

/// Spatial inertia at a frame origin of a body of mass m whose CoG lies on the frame's +y axis
/// with first moment h = m·c_y and rotational inertia Io about the origin:
/// I = [Io −h 0; −h m 0; 0 0 m].
template <typename Scalar>
Mat3<Scalar> inertia_on_axis(const Scalar& m, const Scalar& h, const Scalar& Io) {
  Mat3<Scalar> I;
  I << Io, -h, Scalar(0), -h, m, Scalar(0), Scalar(0), Scalar(0), m;
  return I;
}

/// I v for I = inertia_on_axis(m, h, Io): [Io ω − h vx, m vx − h ω, m vy].
template <typename Scalar>
Vec3<Scalar> inertia_times(const Scalar& m, const Scalar& h, const Scalar& Io,
                           const Vec3<Scalar>& v) {
  return Vec3<Scalar>(ab_minus_cd(Io, v(0), h, v(1)), ab_minus_cd(m, v(1), h, v(0)), m * v(2));
}

/// Motion subspace of joint i: S_0 = [0, 1, 0] (cart, along x), S_i = [−1, 0, 0] (clockwise hinge).
template <typename Scalar>
Vec3<Scalar> joint_axis(int i) {
  return i == 0 ? Vec3<Scalar>(Scalar(0), Scalar(1), Scalar(0))
                : Vec3<Scalar>(Scalar(-1), Scalar(0), Scalar(0));
}

/// Sᵢᵀ f, the joint-space component of a force.
template <typename Scalar>
Scalar joint_component(int i, const Vec3<Scalar>& f) {
  return i == 0 ? f(1) : Scalar(-f(0));
}

}  // namespace ipend::spatial
