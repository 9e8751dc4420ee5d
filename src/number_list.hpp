// SPDX-License-Identifier: MIT
#pragma once
// The one number and number-list syntax of every `ipend` subcommand (docs/CLI.md, "Numbers and
// lists"). Header-only, no CLI11: the fuzzer (libFuzzer under ASan/UBSan) includes it alone.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>

namespace ipend::cli {

/// Bad command-line input: main prints "ipend: <what>" on one line and exits with code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace number_list_detail {

/// `text` for an error message: control bytes and bytes >= 0x80 as \xNN, at most 64 characters.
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

inline bool is_space(char c) { return c == ' ' || c == '\t'; }

[[noreturn]] inline void fail(const std::string& option, const std::string& item, const char* why) {
  throw UsageError(option + ": '" + shown(item) + "' " + why);
}

/// A plain decimal number [+-]digits[.digits][e[+-]digits] (std::from_chars' general format,
/// so also "inf" and "nan", refused here), all of `s`.
inline double plain(const std::string& option, const std::string& item, const std::string& s) {
  std::string digits = s;
  if (!digits.empty() && digits[0] == '+') digits.erase(0, 1);
  // "+-1", "++1" and a sign-less "-" are not numbers; from_chars takes one leading '-' only.
  if (digits.empty() || digits[0] == '+' || (s.size() > digits.size() && digits[0] == '-'))
    fail(option, item, "is not a number");
  double x = 0.0;
  const char* begin = digits.data();
  const char* end = begin + digits.size();
  const std::from_chars_result r = std::from_chars(begin, end, x, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) fail(option, item, "is beyond the range of a double");
  if (r.ec != std::errc() || r.ptr != end) fail(option, item, "is not a number");
  if (!std::isfinite(x)) fail(option, item, "is not a finite number");
  return x;
}

}  // namespace number_list_detail

/// One number: a decimal ("0.1", "-2e-3", "+4") or a multiple of pi: "pi", "-pi", "pi/2",
/// "2*pi", "-3*pi/4", "0.5*pi" ([sign][a*]pi[/b], a and b decimals, b != 0). Spaces and tabs
/// around it are ignored. Throws UsageError naming `option` and the text otherwise (empty, NaN,
/// inf, out of range, garbage).
inline double parse_number(const std::string& option, const std::string& text) {
  namespace d = number_list_detail;
  std::size_t b = 0, e = text.size();
  while (b < e && d::is_space(text[b])) ++b;
  while (e > b && d::is_space(text[e - 1])) --e;
  const std::string item = text.substr(b, e - b);
  if (item.empty()) throw UsageError(option + ": empty number in '" + d::shown(text) + "'");
  const std::size_t pi = item.find("pi");
  if (pi == std::string::npos) return d::plain(option, item, item);
  if (item.find("pi", pi + 2) != std::string::npos) d::fail(option, item, "is not a number");
  // [sign][a*]pi[/b]
  double factor = 1.0;
  const std::string before = item.substr(0, pi);
  if (before == "-") {
    factor = -1.0;
  } else if (before == "+" || before.empty()) {
    factor = 1.0;
  } else if (before.size() >= 2 && before.back() == '*') {
    factor = d::plain(option, item, before.substr(0, before.size() - 1));
  } else {
    d::fail(option, item, "is not a number");
  }
  const std::string after = item.substr(pi + 2);
  double divisor = 1.0;
  if (!after.empty()) {
    if (after[0] != '/' || after.size() < 2) d::fail(option, item, "is not a number");
    divisor = d::plain(option, item, after.substr(1));
    if (divisor == 0.0) d::fail(option, item, "divides by zero");
  }
  const double x = factor * 3.14159265358979323846 / divisor;
  if (!std::isfinite(x)) d::fail(option, item, "is beyond the range of a double");
  return x;
}

/// A list of numbers (each as parse_number reads it) separated by commas; spaces and tabs around
/// a comma are ignored, and a run of spaces or tabs alone also separates, so "0,0.1,-pi/2",
/// "0, 0.1, -pi/2" and "0 0.1 -pi/2" are the same list. An empty item ("0,,1", "0,", ",0", "")
/// is an error. Throws UsageError naming `option` and the offending text.
inline Eigen::VectorXd parse_number_list(const std::string& option, const std::string& text) {
  namespace d = number_list_detail;
  std::vector<double> values;
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n && d::is_space(text[i])) ++i;
  if (i == n)
    throw UsageError(option + ": expected a list of numbers, got '" + d::shown(text) + "'");
  while (true) {
    // item: up to the next comma or blank
    std::size_t j = i;
    while (j < n && text[j] != ',' && !d::is_space(text[j])) ++j;
    if (j == i) throw UsageError(option + ": empty item in '" + d::shown(text) + "'");
    values.push_back(parse_number(option, text.substr(i, j - i)));
    // separator: blanks, at most one comma, blanks
    std::size_t k = j;
    while (k < n && d::is_space(text[k])) ++k;
    bool comma = false;
    if (k < n && text[k] == ',') {
      comma = true;
      ++k;
      while (k < n && d::is_space(text[k])) ++k;
    }
    if (k == n) {
      if (comma) throw UsageError(option + ": empty item in '" + d::shown(text) + "'");
      break;
    }
    i = k;
  }
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (std::size_t k = 0; k < values.size(); ++k) v(static_cast<Eigen::Index>(k)) = values[k];
  return v;
}

}  // namespace ipend::cli
