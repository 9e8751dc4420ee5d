// SPDX-License-Identifier: MIT
#pragma once

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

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

namespace detail {

[[noreturn]] inline void fail(const std::string& field, const std::string& what) {
  throw InvalidArgument(field + ": " + what);
}

inline void require_size(const char* name, Eigen::Index got, Eigen::Index expected) {
  if (got != expected)
    fail(name, "expected " + std::to_string(expected) + " entries, got " + std::to_string(got));
}

/// Throws unless v has `expected` entries, all finite: "q[2]: must be finite, got nan".
template <typename Derived>
void require_vector(const char* name, const Eigen::MatrixBase<Derived>& v, Eigen::Index expected) {
  require_size(name, v.size(), expected);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = value_of(v(i));
    if (!std::isfinite(x))
      fail(std::string(name) + "[" + std::to_string(i) + "]", "must be finite, got " + format_number(x));
  }
}

template <typename Scalar>
void require_finite(const char* name, const Scalar& x) {
  if (!std::isfinite(value_of(x))) fail(name, "must be finite, got " + format_number(value_of(x)));
}

}  // namespace detail
}  // namespace ipend
