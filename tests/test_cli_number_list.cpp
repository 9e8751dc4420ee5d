// SPDX-License-Identifier: MIT
// src/number_list.hpp: the number and list syntax of every ipend subcommand (docs/CLI.md).
#include <doctest/doctest.h>

#include <cmath>
#include <complex>
#include <string>

#include "../src/number_list.hpp"

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_number_list {

namespace {

using ipend::cli::parse_number;
using ipend::cli::parse_number_list;
using ipend::cli::UsageError;

/// The message parse_number_list throws for `text`, or "" if it parses.
std::string error_of(const std::string& text) {
  try {
    parse_number_list("--q", text);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("number list: commas and blanks separate and pi forms are exact multiples of pi") {
  const double pi = std::acos(-1.0);
  const Eigen::VectorXd a = parse_number_list("--q", "0,0.1,-2e-3");
  REQUIRE(a.size() == 3);
  CHECK(a(0) == 0.0);
  CHECK(a(1) == 0.1);
  CHECK(a(2) == -2e-3);
  // the same list however it is spaced
  for (const char* text : {"0, 0.1, -2e-3", " 0 ,0.1 ,\t-2e-3 ", "0 0.1 -2e-3", "+0,0.1,-2e-3"})
    CHECK(parse_number_list("--q", text) == a);
  const Eigen::VectorXd p = parse_number_list("--at", "pi,-pi,pi/2,2*pi,-3*pi/4,0.5*pi,+pi");
  REQUIRE(p.size() == 7);
  CHECK(p(0) == pi);
  CHECK(p(1) == -pi);
  CHECK(p(2) == pi / 2);
  CHECK(p(3) == 2 * pi);
  CHECK(p(4) == -3 * pi / 4);
  CHECK(p(5) == 0.5 * pi);
  CHECK(p(6) == pi);
  CHECK(parse_number("--u", " 4 ") == 4.0);
}

TEST_CASE("number list: every bad item is one line naming the option and the text") {
  CHECK(error_of("0,,1") == "--q: empty item in '0,,1'");
  CHECK(error_of("0,1,") == "--q: empty item in '0,1,'");
  CHECK(error_of(",0") == "--q: empty item in ',0'");
  CHECK(error_of("") == "--q: expected a list of numbers, got ''");
  CHECK(error_of("  ") == "--q: expected a list of numbers, got '  '");
  CHECK(error_of("0,nan,1") == "--q: 'nan' is not a finite number");
  CHECK(error_of("inf") == "--q: 'inf' is not a finite number");
  CHECK(error_of("-infinity") == "--q: '-infinity' is not a finite number");
  CHECK(error_of("1e999") == "--q: '1e999' is beyond the range of a double");
  CHECK(error_of("1e308*pi") == "--q: '1e308*pi' is beyond the range of a double");
  CHECK(error_of("0,abc") == "--q: 'abc' is not a number");
  CHECK(error_of("0x10") == "--q: '0x10' is not a number");
  CHECK(error_of("1;2") == "--q: '1;2' is not a number");
  CHECK(error_of("+-1") == "--q: '+-1' is not a number");
  CHECK(error_of("++1") == "--q: '++1' is not a number");
  CHECK(error_of("pipi") == "--q: 'pipi' is not a number");
  CHECK(error_of("2pi") == "--q: '2pi' is not a number");
  CHECK(error_of("*pi") == "--q: '*pi' is not a number");
  CHECK(error_of("pi/") == "--q: 'pi/' is not a number");
  CHECK(error_of("pi/0") == "--q: 'pi/0' divides by zero");
  CHECK(error_of("pi*2") == "--q: 'pi*2' is not a number");
  CHECK(error_of("PI") == "--q: 'PI' is not a number");
  CHECK(error_of(std::string("1\n2\x01", 4)) == "--q: '1\\x0a2\\x01' is not a number");
  CHECK(error_of(std::string("\xff\x00", 2)) == "--q: '\\xff\\x00' is not a number");
  // a long item is shown cut, the message stays one short line
  const std::string e = error_of(std::string(10000, 'a'));
  CHECK(e.size() < 100);
  CHECK(e.find('\n') == std::string::npos);
}

TEST_CASE("complex list: real - imaginary and both parts as place --poles reads them") {
  using C = std::complex<double>;
  const Eigen::VectorXcd z =
      ipend::parse_complex_list<UsageError>("--poles", "-2, 3i,-i,+i,-1+2i,-1-1.5j,1e-3-2e+1i,pi/2+2i");
  REQUIRE(z.size() == 8);
  CHECK(z(0) == C(-2, 0));
  CHECK(z(1) == C(0, 3));
  CHECK(z(2) == C(0, -1));
  CHECK(z(3) == C(0, 1));
  CHECK(z(4) == C(-1, 2));
  CHECK(z(5) == C(-1, -1.5));
  CHECK(z(6) == C(1e-3, -20));  // the exponent's signs do not split the parts
  CHECK(z(7) == C(std::acos(-1.0) / 2, 2));
  const auto error = [](const char* text) {
    try {
      ipend::parse_complex_list<UsageError>("--poles", text);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error("-1+2k") == "--poles: '-1+2k' is not a number");
  CHECK(error("a+2i") == "--poles: 'a+2i' is not a complex number (expected e.g. -1+2i, 3i, -2)");
  CHECK(error("1+ii") == "--poles: '1+ii' is not a complex number (expected e.g. -1+2i, 3i, -2)");
  CHECK(error("-1,,2") == "--poles: empty item in '-1,,2'");
  CHECK(error("") == "--poles: expected a list of complex numbers, got ''");
}

}  // namespace ipend_test_cli_number_list
