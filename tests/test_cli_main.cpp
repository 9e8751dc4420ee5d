// SPDX-License-Identifier: MIT
// The top level of the `ipend` tool: --version, help, unknown commands, a missing command.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli main: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_main {

using namespace ipend::test;

namespace {
int lines(const std::string& s) {
  int n = 0;
  for (char ch : s) n += ch == '\n';
  return n;
}
}  // namespace

TEST_CASE("cli: --version prints the project version of CMakeLists.txt") {
  std::ifstream in(std::string(IPEND_SOURCE_DIR) + "/CMakeLists.txt");
  std::stringstream text;
  text << in.rdbuf();
  std::smatch m;
  const std::string cmake = text.str();
  REQUIRE(std::regex_search(cmake, m, std::regex(R"(project\(ipend VERSION ([0-9.]+))")));
  const Result r = ipend_cli("--version");
  CHECK(r.code == 0);
  CHECK(r.out == "ipend " + m[1].str() + "\n");
}

TEST_CASE("cli: help lists the commands and says how to get a command's options") {
  const Result r = ipend_cli("help");
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  for (const char* command : {"simulate", "swingup", "eval", "lqr", "animate", "equations"})
    CHECK(r.out.find(command) != std::string::npos);
  CHECK(r.out.find("ipend <command> --help") != std::string::npos);
  const Result top = ipend_cli("--help");
  CHECK(top.code == 0);
  CHECK(top.out == r.out);
  const Result sim = ipend_cli("help simulate");
  CHECK(sim.code == 0);
  CHECK(sim.out.find("--controller") != std::string::npos);
  const Result bad = ipend_cli("help simulte");
  CHECK(bad.code == 2);
  CHECK(bad.err.find("unknown command 'simulte'") != std::string::npos);
}

TEST_CASE("cli: an unknown command is named with the closest one and a missing one is an error") {
  const Result r = ipend_cli("simulte examples/models/single.json");
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.find("unknown command 'simulte'; did you mean 'simulate'?") != std::string::npos);
  const Result far = ipend_cli("frobnicate");
  CHECK(far.code == 2);
  CHECK(far.err.find("did you mean") == std::string::npos);
  const Result none = ipend_cli("");
  CHECK(none.code == 2);
  CHECK(lines(none.err) == 1);
  CHECK(none.err.find("a command is required") != std::string::npos);
}

TEST_CASE("cli: simulate --rail 0 is refused as its message says") {
  const Result r = ipend_cli("simulate " +
                             quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/single.json") +
                             " --t-end 1 --rail 0");
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK(r.err.find("--rail: must be > 0, got 0") != std::string::npos);
}

#endif

}  // namespace ipend_test_cli_main
