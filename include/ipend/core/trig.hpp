// SPDX-License-Identifier: MIT
#pragma once

/// sin and cos fast and exact to the quarter turn: one kernel (Cody–Waite reduction by π/2,
/// fdlibm's minimax polynomials, the quadrant by bit selection) for one double, two doubles in one
/// SSE2 register, and W doubles in Lanes<W>, the SIMD value type of the row-batched kernels; each
/// lane gives the bits of the one-double kernel. Other scalar types (long double, autodiff) go to
/// std::sin/std::cos.

#include <cmath>
#include <cstdint>
#include <cstring>

#include "ipend/core/check.hpp"

namespace ipend {
namespace detail {

#if defined(__GNUC__) || defined(__clang__)
#define IPEND_HAVE_VECTOR_EXTENSIONS 1
/// Two doubles and two 64-bit words in one SSE2 register (GCC/Clang vector extensions), for the
/// sin/cos of two links at once.
typedef double Double2 __attribute__((vector_size(16)));
typedef std::uint64_t Bits2 __attribute__((vector_size(16)));
#endif

/// (s, c) = (sin, cos)(a + k·π/2) from sa = sin a, ca = cos a: exact swaps and sign flips.
template <typename Scalar>
void quarter_turn(int k, const Scalar& sa, const Scalar& ca, Scalar& s, Scalar& c) {
  switch (k & 3) {
    case 0:
      s = sa;
      c = ca;
      break;
    case 1:
      s = ca;
      c = -sa;
      break;
    case 2:
      s = -sa;
      c = -ca;
      break;
    default:
      s = -ca;
      c = sa;
      break;
  }
}

/// The kernel of sin_cos_double for one lane type (V = double, B = std::uint64_t) or two
/// (V = Double2, B = Bits2): valid for |a| < 8e5.
template <typename V, typename B>
IPEND_ALWAYS_INLINE void sin_cos_kernel(const V& a, std::uint64_t k, V& s, V& c) {
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double p1 = 1.57079632673412561417e+00, p2 = 6.07710050630396597660e-11,
                   p3 = 2.02226624871116645580e-21;
  // 1.5·2^52: the sum t rounds a·2/π to the integer j, which then sits in t's low mantissa bits.
  constexpr double shifter = 6755399441055744.0;
  const V t = a * two_over_pi + shifter;
  const V j = t - shifter;
  const V r = (a - j * p1) - (j * p2 + j * p3);
  // fdlibm's minimax coefficients, evaluated by Estrin's scheme (the powers z, z², z⁴ in
  // parallel) rather than Horner's: half the dependent steps, for the same accuracy.
  const V z = r * r, z2 = z * z, z4 = z2 * z2;
  const V sp = (-1.66666666666666324348e-01 + z * 8.33333333332248946124e-03) +
               z2 * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +
               z4 * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
  const V sr = r + (r * z) * sp;
  const V cp = (4.16666666666666019037e-02 + z * -1.38888888888741095749e-03) +
               z2 * (2.48015872894767294178e-05 + z * -2.75573143513906633035e-07) +
               z4 * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11);
  const V hz = 0.5 * z, w = 1.0 - hz;
  const V cr = w + (((1.0 - w) - hz) + z2 * cp);
  // Quadrant q: (sin, cos) = (sr, cr), (cr, −sr), (−sr, −cr), (−cr, sr) for q = 0, 1, 2, 3.
  B q, sb, cb;
  std::memcpy(&q, &t, sizeof q);
  std::memcpy(&sb, &sr, sizeof sb);
  std::memcpy(&cb, &cr, sizeof cb);
  q += k;
  const std::uint64_t sign = std::uint64_t(1) << 63;
  const B swap = std::uint64_t(0) - (q & std::uint64_t(1));
  const B sbits = ((sb & ~swap) | (cb & swap)) ^ ((q << 62) & sign);
  const B cbits = ((cb & ~swap) | (sb & swap)) ^ (((q + std::uint64_t(1)) << 62) & sign);
  std::memcpy(&s, &sbits, sizeof s);
  std::memcpy(&c, &cbits, sizeof c);
}

/// sin and cos of a + k·π/2 for a double a, at once and inline: a = j·π/2 + r with a three-part
/// Cody–Waite reduction (exact j·p_m for |j| < 2^20), fdlibm's minimax kernels on |r| ≤ π/4, and
/// the quadrant (j + k) mod 4 applied by selecting and sign-flipping bits (no branch, so angles
/// that cross quadrants from one link to the next cost nothing extra). Within 1 ulp of the
/// correctly rounded values in our tests, and the quarter turn k is exact; |a| ≥ 8e5 (and NaN)
/// go to std::sin/std::cos. About 3× cheaper than a libm sincos call.
IPEND_ALWAYS_INLINE void sin_cos_double(double a, int k, double& s, double& c) {
  if (!(std::abs(a) < 8.0e5)) {
    quarter_turn(k, std::sin(a), std::cos(a), s, c);
    return;
  }
  sin_cos_kernel<double, std::uint64_t>(a, static_cast<std::uint64_t>(k), s, c);
}

/// s_i = sin(a_i + k·π/2), c_i = cos(a_i + k·π/2) for i < count: sin_cos_double, two lanes at a
/// time where the compiler has vector extensions (the same operations, so the same bits).
IPEND_ALWAYS_INLINE void sin_cos_double_array(const double* a, int count, int k, double* s,
                                              double* c) {
  int i = 0;
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  for (; i + 1 < count; i += 2) {
    if (!(std::abs(a[i]) < 8.0e5 && std::abs(a[i + 1]) < 8.0e5)) {
      sin_cos_double(a[i], k, s[i], c[i]);
      sin_cos_double(a[i + 1], k, s[i + 1], c[i + 1]);
      continue;
    }
    // Lane by lane, not one 16-byte copy: a[i], a[i + 1] are often just stored (or still in
    // registers), and a 16-byte load of two 8-byte stores misses store-to-load forwarding
    // (a stall of ~17 ns of 42 per call measured on the closed form, n = 2).
    const Double2 x = {a[i], a[i + 1]};
    Double2 sv, cv;
    sin_cos_kernel<Double2, Bits2>(x, static_cast<std::uint64_t>(k), sv, cv);
    s[i] = sv[0];
    s[i + 1] = sv[1];
    c[i] = cv[0];
    c[i + 1] = cv[1];
  }
#endif
  for (; i < count; ++i) sin_cos_double(a[i], k, s[i], c[i]);
}

#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
/// Which of W lanes a condition holds for (all bits set there), as a class: a plain vector type
/// would change the calling convention between AVX and non-AVX code.
template <int W>
struct LaneMask {
  typedef std::int64_t Vec __attribute__((vector_size(8 * W)));
  Vec m;
  IPEND_ALWAYS_INLINE LaneMask& operator&=(const LaneMask& o) {
    m &= o.m;
    return *this;
  }
  /// Whether every lane is set.
  IPEND_ALWAYS_INLINE bool all() const {
    std::int64_t lane[W], every = -1;
    std::memcpy(lane, &m, sizeof m);
    for (int l = 0; l < W; ++l) every &= lane[l];
    return every == -1;
  }
};

/// W doubles handled as one value, every operation lane by lane (GCC/Clang vector extensions, one
/// or two SIMD registers): the value type of the row-batched kernels (ipend/integration/batch.hpp),
/// which step W states at once. A double converts to every lane; each lane's result has the bits
/// the same operations give on a double.
template <int W>
struct Lanes {
  typedef double Vec __attribute__((vector_size(8 * W)));
  typedef std::uint64_t Bits __attribute__((vector_size(8 * W)));
  Vec x;

  using Mask = LaneMask<W>;

  Lanes() = default;                                     // uninitialized, as a double
  IPEND_ALWAYS_INLINE Lanes(double a) : x(Vec{} + a) {}  // NOLINT(google-explicit-constructor)
  IPEND_ALWAYS_INLINE explicit Lanes(const Vec& v) : x(v) {}

  IPEND_ALWAYS_INLINE friend Lanes operator+(const Lanes& a, const Lanes& b) {
    return Lanes(a.x + b.x);
  }
  IPEND_ALWAYS_INLINE friend Lanes operator-(const Lanes& a, const Lanes& b) {
    return Lanes(a.x - b.x);
  }
  IPEND_ALWAYS_INLINE friend Lanes operator*(const Lanes& a, const Lanes& b) {
    return Lanes(a.x * b.x);
  }
  IPEND_ALWAYS_INLINE friend Lanes operator/(const Lanes& a, const Lanes& b) {
    return Lanes(a.x / b.x);
  }
  IPEND_ALWAYS_INLINE friend Lanes operator-(const Lanes& a) { return Lanes(-a.x); }
  IPEND_ALWAYS_INLINE Lanes& operator+=(const Lanes& b) {
    x += b.x;
    return *this;
  }
  IPEND_ALWAYS_INLINE Lanes& operator-=(const Lanes& b) {
    x -= b.x;
    return *this;
  }
  IPEND_ALWAYS_INLINE Lanes& operator*=(const Lanes& b) {
    x *= b.x;
    return *this;
  }
  /// std::tanh on every lane (the Coulomb friction law, model/friction.hpp): each lane has the
  /// bits of the double computation.
  friend Lanes tanh(const Lanes& a) {
    double lane[W];
    std::memcpy(lane, &a.x, sizeof lane);
    for (int l = 0; l < W; ++l) lane[l] = std::tanh(lane[l]);
    Lanes r;
    std::memcpy(&r.x, lane, sizeof lane);
    return r;
  }
};

/// The lanes whose value is finite (x − x is 0 for finite x, NaN for ±∞ and NaN).
template <int W>
IPEND_ALWAYS_INLINE typename Lanes<W>::Mask finite_lanes(const Lanes<W>& a) {
  return {(a.x - a.x) == 0.0};
}

/// sin_cos_kernel on every lane of a[i], i < count. Returns the lanes inside the kernel's range
/// |a| < 8e5 (a² < 6.4e11: rounding never lets a larger |a| or a NaN pass); the caller takes
/// sin_cos_double where a lane is outside, and discards these results.
template <int W>
IPEND_ALWAYS_INLINE typename Lanes<W>::Mask sin_cos_n(const Lanes<W>* a, int count, int k,
                                                      Lanes<W>* s, Lanes<W>* c) {
  typename Lanes<W>::Mask in_range = {a[0].x * a[0].x < 6.4e11};
  for (int i = 0; i < count; ++i) {
    if (i > 0) in_range &= {a[i].x * a[i].x < 6.4e11};
    sin_cos_kernel<typename Lanes<W>::Vec, typename Lanes<W>::Bits>(
        a[i].x, static_cast<std::uint64_t>(k), s[i].x, c[i].x);
  }
  return in_range;
}
#endif

/// s = sin(a + k·π/2), c = cos(a + k·π/2), the quarter turn k exact: the inline kernel for double
/// and float, std::sin/std::cos and a quadrant swap otherwise (long double, autodiff).
template <typename Scalar>
void sin_cos_quarter(const Scalar& a, int k, Scalar& s, Scalar& c) {
  using std::cos;
  using std::sin;
  quarter_turn(k, Scalar(sin(a)), Scalar(cos(a)), s, c);
}
IPEND_ALWAYS_INLINE void sin_cos_quarter(const double& a, int k, double& s, double& c) {
  sin_cos_double(a, k, s, c);
}
IPEND_ALWAYS_INLINE void sin_cos_quarter(const float& a, int k, float& s, float& c) {
  double sd, cd;
  sin_cos_double(static_cast<double>(a), k, sd, cd);
  s = static_cast<float>(sd);
  c = static_cast<float>(cd);
}

/// s = sin a, c = cos a.
template <typename Scalar>
void sin_cos(const Scalar& a, Scalar& s, Scalar& c) {
  sin_cos_quarter(a, 0, s, c);
}

}  // namespace detail
}  // namespace ipend
