// SPDX-License-Identifier: MIT
#pragma once
// The CLI's usage error and its number and list readers: ipend/io/numbers.hpp's one syntax
// (docs/CLI.md, "Numbers and lists"), throwing UsageError. No CLI11: the fuzzer includes it alone.

#include <ipend/io/numbers.hpp>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace ipend::cli {

/// Bad command-line input: main prints "ipend: <what>" on one line and exits with code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One number as ipend::parse_number reads it; throws UsageError naming `option`.
inline double parse_number(const std::string& option, const std::string& text) {
  return ipend::parse_number<UsageError>(option, text);
}

/// A list of numbers as ipend::parse_number_list reads it; throws UsageError naming `option`.
inline Eigen::VectorXd parse_number_list(const std::string& option, const std::string& text) {
  return ipend::parse_number_list<UsageError>(option, text);
}

}  // namespace ipend::cli
