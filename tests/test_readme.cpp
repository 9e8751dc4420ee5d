// SPDX-License-Identifier: MIT
// The README's C++ usage example is examples/quickstart.cpp, which CMake builds; here it runs and
// its printed M is Bogdanov's closed form (docs/MODEL.md §8).
#include <cstdio>
#include <fstream>
#include <sstream>

#include "support.hpp"

namespace {
std::string readme_test_text(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("the README's usage example is examples/quickstart.cpp - verbatim") {
  const std::string readme = readme_test_text(IPEND_SOURCE_DIR "/README.md");
  std::string code = readme_test_text(IPEND_SOURCE_DIR "/examples/quickstart.cpp");
  code = code.substr(code.find('\n') + 1);  // the SPDX line is not shown in the README
  CHECK(readme.find("```cpp\n" + code + "```") != std::string::npos);
}

TEST_CASE("the README's usage example prints M of Bogdanov's closed form at its q") {
  std::FILE* pipe = popen("'" IPEND_QUICKSTART "'", "r");
  REQUIRE(pipe != nullptr);
  std::string out;
  char buffer[512];
  for (std::size_t k; (k = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, k);
  REQUIRE(pclose(pipe) == 0);
  INFO("quickstart printed:\n" << out);
  const std::size_t at = out.find("M =\n");
  REQUIRE(at != std::string::npos);
  std::istringstream in(out.substr(at + 4));
  Eigen::Matrix3d printed;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      in >> printed(i, j);
      REQUIRE_FALSE(in.fail());
    }
  // m0 1.5, m1 0.5, m2 0.75, L1 0.5, L2 0.75, uniform rods; q = (0, 0.1, -0.05) as in the example.
  const double m0 = 1.5, m1 = 0.5, m2 = 0.75, L1 = 0.5, L2 = 0.75, t1 = 0.1, t2 = -0.05;
  const double d1 = m0 + m1 + m2, d2 = (m1 / 2 + m2) * L1, d3 = m2 * L2 / 2,
               d4 = (m1 / 3 + m2) * L1 * L1, d5 = m2 * L1 * L2 / 2, d6 = m2 * L2 * L2 / 3;
  Eigen::Matrix3d M;
  M << d1, d2 * std::cos(t1), d3 * std::cos(t2), d2 * std::cos(t1), d4, d5 * std::cos(t1 - t2),
      d3 * std::cos(t2), d5 * std::cos(t1 - t2), d6;
  // std::cout prints 6 significant digits.
  IPEND_CHECK_CLOSE(printed, M, 1e-12, 1e-5);
}
