// SPDX-License-Identifier: MIT
#pragma once

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>
#include <system_error>
#include <type_traits>

#include <Eigen/Core>

namespace Eigen {
// Declared only: the core headers support Eigen's autodiff scalar without including it (users of
// autodiff include <unsupported/Eigen/AutoDiff> themselves).
template <typename DerivativeType>
class AutoDiffScalar;
}  // namespace Eigen

#if defined(__GNUC__) || defined(__clang__)
/// Forces inlining of the small kernels the O(n) loops call once per link (GCC otherwise keeps
/// them out of line in large loop bodies, and the call costs more than the kernel).
#define IPEND_ALWAYS_INLINE inline __attribute__((always_inline))
/// Keeps an error path out of line and out of the hot code.
#define IPEND_COLD __attribute__((cold, noinline))
/// A pointer that no other pointer in its scope aliases (lets row loops vectorize unchecked).
#define IPEND_RESTRICT __restrict__
/// Unrolls the next loop of compile-time length completely, at -O2 too (the lane kernels keep
/// their arrays in registers only when unrolled).
#if defined(__clang__)
#define IPEND_UNROLL _Pragma("unroll")
#else
#define IPEND_UNROLL _Pragma("GCC unroll 16")
#endif
#else
#define IPEND_UNROLL
#define IPEND_RESTRICT
#define IPEND_ALWAYS_INLINE inline
#define IPEND_COLD
#endif

namespace ipend {

/// The exception every bad argument raises; what() names the argument or field and the value,
/// e.g. "links[1].mass: must be > 0, got -0.2".
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Shortest text that reads back to the same double ("0.2", "-1e-300", "nan", "inf").
inline std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// The plain number inside a scalar: the value itself, or the value of an autodiff scalar.
template <typename Scalar>
double value_of(const Scalar& x) {
  return static_cast<double>(x);
}
template <typename Derivatives>
double value_of(const Eigen::AutoDiffScalar<Derivatives>& x) {
  return value_of(x.value());
}

/// `text` for an error message: control bytes and bytes >= 0x7f as \xNN, at most 64 characters
/// (then "..."), so that an error quoting user input stays one short line: "unknown command
/// 'sim\x0aulate'".
inline std::string shown(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (out.size() >= 64) {
      out += "...";
      break;
    }
    const auto u = static_cast<unsigned char>(text[i]);
    if (u < 0x20 || u >= 0x7f) {
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += text[i];
    }
  }
  return out;
}

namespace detail {

using ipend::shown;

[[noreturn]] inline void fail(const std::string& field, const std::string& what) {
  throw InvalidArgument(field + ": " + what);
}

IPEND_COLD inline void fail_size(const char* name, Eigen::Index got, Eigen::Index expected) {
  fail(name, "expected " + std::to_string(expected) + " entries, got " + std::to_string(got));
}

inline void require_size(const char* name, Eigen::Index got, Eigen::Index expected) {
  if (got != expected) fail_size(name, got, expected);
}

/// Throws "name[i]: must be finite, got x" for the first non-finite entry of v.
template <typename Derived>
IPEND_COLD void fail_not_finite(const char* name, const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = value_of(v(i));
    if (!std::isfinite(x))
      fail(std::string(name) + "[" + std::to_string(i) + "]",
           "must be finite, got " + format_number(x));
  }
}

/// Whether every entry of v is finite. For the built-in float types one branch-free pass:
/// Σ 0·v_i is ±0 when every v_i is finite and NaN as soon as one is NaN or ±∞.
template <typename Derived>
IPEND_ALWAYS_INLINE bool all_finite(const Eigen::MatrixBase<Derived>& v) {
  using S = typename Derived::Scalar;
  if constexpr (std::is_floating_point_v<S>) {
    S even(0), odd(0);
    Eigen::Index i = 0;
    for (; i + 1 < v.size(); i += 2) {
      even += v(i) * S(0);
      odd += v(i + 1) * S(0);
    }
    if (i < v.size()) even += v(i) * S(0);
    return even + odd == S(0);
  } else {
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (!std::isfinite(value_of(v(i)))) return false;
    return true;
  }
}

/// Throws unless v has `expected` entries, all finite: "q[2]: must be finite, got nan".
template <typename Derived>
IPEND_ALWAYS_INLINE void require_vector(const char* name, const Eigen::MatrixBase<Derived>& v,
                                        Eigen::Index expected) {
  if (v.size() != expected) fail_size(name, v.size(), expected);
  if (!all_finite(v)) fail_not_finite(name, v);
}

IPEND_COLD inline void fail_not_finite(const char* name, double x) {
  fail(name, "must be finite, got " + format_number(x));
}

template <typename Scalar>
IPEND_ALWAYS_INLINE void require_finite(const char* name, const Scalar& x) {
  if (!std::isfinite(value_of(x))) fail_not_finite(name, value_of(x));
}

/// The arguments of every forward-dynamics function: u finite, then q and v with nv finite
/// entries each (first failure wins: "u: …", "q[1]: …", "v: expected 3 entries, got 2").
template <typename Scalar, typename DQ, typename DV>
IPEND_ALWAYS_INLINE void require_arguments(Eigen::Index nv, const Eigen::MatrixBase<DQ>& q,
                                           const Eigen::MatrixBase<DV>& v, const Scalar& u) {
  require_finite("u", u);
  require_vector("q", q, nv);
  require_vector("v", v, nv);
}

/// Throws unless `indices` names states of z (2(n + 1) = nz entries), at least one, each once:
/// "measured: must list at least one state index, got none", "measured[1]: must be in [0, 3],
/// got 4", "measured[1]: repeats state index 2" (field `name`).
inline void require_state_indices(const std::string& name, const std::vector<int>& indices, int nz) {
  if (indices.empty()) fail(name, "must list at least one state index, got none");
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const std::string at = name + "[" + std::to_string(k) + "]";
    if (indices[k] < 0 || indices[k] >= nz)
      fail(at, "must be in [0, " + std::to_string(nz - 1) + "], got " + std::to_string(indices[k]));
    for (std::size_t j = 0; j < k; ++j)
      if (indices[j] == indices[k]) fail(at, "repeats state index " + std::to_string(indices[k]));
  }
}

}  // namespace detail
}  // namespace ipend
