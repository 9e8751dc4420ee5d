// SPDX-License-Identifier: MIT
// Fixtures for tests/main.cpp's guards, marked doctest::skip(): never run, listed or counted
// unless asked for by name with --no-skip, which only the guard tests in tests/CMakeLists.txt do
// (each expects the exit code and the message of its guard).
#include "support.hpp"

// The name is the planted fault: a ';' would split the CTest entry into two filters. main.cpp
// must fail the run for it; the body is never the point.
TEST_CASE("doctest guard: a name with a CTest list separator; refused by main" * doctest::skip()) {
  CHECK(true);
}

TEST_CASE("doctest guard: skip_test exits with the skip code" * doctest::skip()) {
  ipend::test::skip_test("the guard's own fixture");
}
