// SPDX-License-Identifier: MIT
// The README's C++ usage example is examples/quickstart.cpp, which CMake builds and CTest runs.
#include <fstream>
#include <sstream>

#include "support.hpp"

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("the README's usage example is examples/quickstart.cpp - verbatim") {
  const std::string readme = slurp(IPEND_SOURCE_DIR "/README.md");
  std::string code = slurp(IPEND_SOURCE_DIR "/examples/quickstart.cpp");
  code = code.substr(code.find('\n') + 1);  // the SPDX line is not shown in the README
  CHECK(readme.find("```cpp\n" + code + "```") != std::string::npos);
}
