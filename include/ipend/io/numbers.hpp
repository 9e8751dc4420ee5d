// SPDX-License-Identifier: MIT
#pragma once

/// The one number syntax of ipend's text inputs: every number option of the CLI and every cell of
/// the CSV files it reads (run CSVs, plans, recorded inputs; docs/CLI.md, "Numbers and lists").
/// A decimal or a multiple of pi; never nan, inf, hexadecimal or out of range. Standard library
/// and Eigen only (the fuzzer includes it alone).

#include <charconv>
#include <cmath>
#include <complex>
#include <cstddef>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>

#include "ipend/core/check.hpp"

namespace ipend {

namespace detail::numbers {

using detail::shown;

inline bool is_space(char c) { return c == ' ' || c == '\t'; }

template <typename Error>
[[noreturn]] void fail(const std::string& option, const std::string& item, const char* why) {
  throw Error(option + ": '" + shown(item) + "' " + why);
}

/// A plain decimal number [+-]digits[.digits][e[+-]digits] (std::from_chars' general format,
/// so also "inf" and "nan", refused here), all of `s`.
template <typename Error>
double plain(const std::string& option, const std::string& item, const std::string& s) {
  std::string digits = s;
  if (!digits.empty() && digits[0] == '+') digits.erase(0, 1);
  // "+-1", "++1" and a sign-less "-" are not numbers; from_chars takes one leading '-' only.
  if (digits.empty() || digits[0] == '+' || (s.size() > digits.size() && digits[0] == '-'))
    fail<Error>(option, item, "is not a number");
  double x = 0.0;
  const char* begin = digits.data();
  const char* end = begin + digits.size();
  const std::from_chars_result r = std::from_chars(begin, end, x, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range)
    fail<Error>(option, item, "is beyond the range of a double");
  if (r.ec != std::errc() || r.ptr != end) fail<Error>(option, item, "is not a number");
  if (!std::isfinite(x)) fail<Error>(option, item, "is not a finite number");
  return x;
}

}  // namespace detail::numbers

/// One number: a decimal ("0.1", "-2e-3", "+4") or a multiple of pi: "pi", "-pi", "pi/2",
/// "2*pi", "-3*pi/4", "0.5*pi" ([sign][a*]pi[/b], a and b decimals, b != 0). Spaces and tabs
/// around it are ignored. Throws Error naming `option` and the text otherwise (empty, NaN,
/// inf, out of range, hexadecimal, garbage). `Error` is the exception type thrown (the CLI's
/// UsageError; InvalidArgument by default).
template <typename Error = InvalidArgument>
double parse_number(const std::string& option, const std::string& text) {
  namespace d = detail::numbers;
  std::size_t b = 0, e = text.size();
  while (b < e && d::is_space(text[b])) ++b;
  while (e > b && d::is_space(text[e - 1])) --e;
  const std::string item = text.substr(b, e - b);
  if (item.empty()) throw Error(option + ": empty number in '" + d::shown(text) + "'");
  const std::size_t pi = item.find("pi");
  if (pi == std::string::npos) return d::plain<Error>(option, item, item);
  if (item.find("pi", pi + 2) != std::string::npos) d::fail<Error>(option, item, "is not a number");
  // [sign][a*]pi[/b]
  double factor = 1.0;
  const std::string before = item.substr(0, pi);
  if (before == "-") {
    factor = -1.0;
  } else if (before == "+" || before.empty()) {
    factor = 1.0;
  } else if (before.size() >= 2 && before.back() == '*') {
    factor = d::plain<Error>(option, item, before.substr(0, before.size() - 1));
  } else {
    d::fail<Error>(option, item, "is not a number");
  }
  const std::string after = item.substr(pi + 2);
  double divisor = 1.0;
  if (!after.empty()) {
    if (after[0] != '/' || after.size() < 2) d::fail<Error>(option, item, "is not a number");
    divisor = d::plain<Error>(option, item, after.substr(1));
    if (divisor == 0.0) d::fail<Error>(option, item, "divides by zero");
  }
  const double x = factor * 3.14159265358979323846 / divisor;
  if (!std::isfinite(x)) d::fail<Error>(option, item, "is beyond the range of a double");
  return x;
}

namespace detail::numbers {

/// The items of a list: separated by commas; spaces and tabs around a comma are ignored, and a
/// run of spaces or tabs alone also separates. An empty item ("0,,1", "0,", ",0", "") throws
/// Error naming `option` (`what` names the list's kind in the message for an empty list).
template <typename Error>
std::vector<std::string> list_items(const std::string& option, const std::string& text,
                                    const char* what) {
  std::vector<std::string> items;
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n && is_space(text[i])) ++i;
  if (i == n) throw Error(option + ": expected a list of " + what + ", got '" + shown(text) + "'");
  while (true) {
    // item: up to the next comma or blank
    std::size_t j = i;
    while (j < n && text[j] != ',' && !is_space(text[j])) ++j;
    if (j == i) throw Error(option + ": empty item in '" + shown(text) + "'");
    items.push_back(text.substr(i, j - i));
    // separator: blanks, at most one comma, blanks
    std::size_t k = j;
    while (k < n && is_space(text[k])) ++k;
    bool comma = false;
    if (k < n && text[k] == ',') {
      comma = true;
      ++k;
      while (k < n && is_space(text[k])) ++k;
    }
    if (k == n) {
      if (comma) throw Error(option + ": empty item in '" + shown(text) + "'");
      break;
    }
    i = k;
  }
  return items;
}

}  // namespace detail::numbers

/// A list of numbers (each as parse_number reads it) separated by commas; spaces and tabs around
/// a comma are ignored, and a run of spaces or tabs alone also separates, so "0,0.1,-pi/2",
/// "0, 0.1, -pi/2" and "0 0.1 -pi/2" are the same list. An empty item ("0,,1", "0,", ",0", "")
/// is an error. Throws Error naming `option` and the offending text.
template <typename Error = InvalidArgument>
Eigen::VectorXd parse_number_list(const std::string& option, const std::string& text) {
  const std::vector<std::string> items = detail::numbers::list_items<Error>(option, text, "numbers");
  Eigen::VectorXd v(static_cast<Eigen::Index>(items.size()));
  for (std::size_t k = 0; k < items.size(); ++k)
    v(static_cast<Eigen::Index>(k)) = parse_number<Error>(option, items[k]);
  return v;
}

/// A list of complex numbers, separated as parse_number_list's items: each a real number ("-2",
/// "pi"), an imaginary one ("3i", "-i", "2.5j") or both ("-1+2i", "-1-1.5i"), each part as
/// parse_number reads it, the imaginary one followed by i or j, no blank inside an item. Throws
/// Error naming `option` and the item otherwise.
template <typename Error = InvalidArgument>
Eigen::VectorXcd parse_complex_list(const std::string& option, const std::string& text) {
  namespace d = detail::numbers;
  const std::vector<std::string> items = d::list_items<Error>(option, text, "complex numbers");
  Eigen::VectorXcd v(static_cast<Eigen::Index>(items.size()));
  for (std::size_t k = 0; k < items.size(); ++k) {
    const std::string& item = items[k];
    double re = 0.0, im = 0.0;
    const char last = item.back();
    if (last == 'i' || last == 'j') {
      // The imaginary part starts at the last sign that is not the first character and does
      // not follow an exponent's e.
      std::size_t at = 0;
      for (std::size_t p = item.size() - 1; p > 0; --p)
        if ((item[p] == '+' || item[p] == '-') && item[p - 1] != 'e' && item[p - 1] != 'E') {
          at = p;
          break;
        }
      std::string imag = item.substr(at, item.size() - 1 - at);
      if (imag.empty() || imag == "+" || imag == "-") imag += "1";
      try {
        if (at > 0) re = parse_number<Error>(option, item.substr(0, at));
        im = parse_number<Error>(option, imag);
      } catch (const Error&) {
        d::fail<Error>(option, item, "is not a complex number (expected e.g. -1+2i, 3i, -2)");
      }
    } else {
      re = parse_number<Error>(option, item);
    }
    v(static_cast<Eigen::Index>(k)) = std::complex<double>(re, im);
  }
  return v;
}

}  // namespace ipend
