// SPDX-License-Identifier: MIT
// The command line on ill-conditioned models (docs/MODEL_FILES.md, "Ill-conditioned models"):
// `ipend eval` prints its JSON as always, exit code 0, plus one warning line on stderr; simulate,
// linearize and lqr warn about their initial state or operating point; no example model warns.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli conditioning: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <string>
#include <tuple>
#include <vector>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs.
namespace ipend_test_cli_conditioning {

using namespace ipend;
using namespace ipend::test;
using nlohmann::json;

namespace {

/// The heavy-tip model: a cart and two 1 m links of 1e-12 kg under a 1e12 kg point tip.
constexpr const char* heavy_tip_model =
    R"({"cart": {"mass": 1e-12}, "links": [{"mass": 1e-12, "length": 1},
        {"mass": 1e-12, "length": 1, "weight": {"shape": "point", "mass": 1e12}}]})";

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    out.push_back(text.substr(start, end == std::string::npos ? end : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

/// Exactly one line on stderr, the warning of `command` about `where`.
void check_one_warning(const Result& r, const std::string& command, const std::string& where) {
  INFO("stderr: " << r.err);
  const std::vector<std::string> l = lines(r.err);
  REQUIRE(l.size() == 1);
  CHECK(r.err.back() == '\n');
  CHECK(l[0].rfind("ipend " + command + ": warning: M(q) is ill-conditioned " + where + " (", 0) ==
        0);
  CHECK(l[0].find("condition estimate ") != std::string::npos);
  CHECK(l[0].find(" > 1e+12)") != std::string::npos);
  CHECK(l[0].find("docs/MODEL_FILES.md") != std::string::npos);
}

Eigen::VectorXd vector_of(const json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

}  // namespace

TEST_CASE(
    "cli conditioning: eval warns once for the heavy-tip model and prints its JSON as always") {
  ScratchFolder dir("cond");
  const std::string model_file = (dir / "heavy_tip.json").string();
  std::ofstream(model_file) << heavy_tip_model;
  const Model<double> model(load_model(model_file));
  Data<double> data(model);
  const Eigen::Vector3d q(0.0, 0.3, 0.5), v = Eigen::Vector3d::Zero();
  const Result r = ipend_cli("eval " + quote(model_file) + " --q 0,0.3,0.5");
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  check_one_warning(r, "eval", "at --q");
  // stdout is what it is without the warning: one line of JSON, the library's numbers bit for
  // bit (however wrong its qdd is there).
  REQUIRE(!r.out.empty());
  CHECK(r.out.find('\n') == r.out.size() - 1);
  CHECK(r.out.find("warning") == std::string::npos);
  const json j = json::parse(r.out);
  CHECK(vector_of(j["qdd"]) == forward_dynamics(model, data, q, v, 0.0));
  CHECK(vector_of(j["h"]) == bias_forces(model, data, q, v));
  CHECK(j["potential"].get<double>() == potential_energy(model, data, q));
  // --fields changes nothing about the warning.
  check_one_warning(ipend_cli("eval " + quote(model_file) + " --q 0,0.3,0.5 --fields qdd"), "eval",
                    "at --q");
}

TEST_CASE("cli conditioning: eval --states warns once for the run and names the worst state") {
  ScratchFolder dir("cond");
  const std::string model_file = (dir / "heavy_tip.json").string(),
                    states = (dir / "states.json").string();
  std::ofstream(model_file) << heavy_tip_model;
  std::ofstream(states) << R"([{"q": [0, 0.3, 0.5]}, {"q": [0, 0.3, 0.5]}, {"q": [1, 0.3, 0.5]}])";
  const Result r = ipend_cli("eval " + quote(model_file) + " --states " + quote(states));
  CHECK(r.code == 0);
  check_one_warning(r, "eval", "at 3 of 3 states, worst states[0]");
  CHECK(json::parse(r.out).size() == 3);
}

TEST_CASE("cli conditioning: a qdd that is not finite is blamed on M's conditioning") {
  // Upright, the heavy-tip model factors to a pivot <= 0 in double: the one-line error says so,
  // rather than "too large for double precision".
  ScratchFolder dir("cond");
  const std::string model_file = (dir / "heavy_tip.json").string();
  std::ofstream(model_file) << heavy_tip_model;
  const Result r = ipend_cli("eval " + quote(model_file) + " --q upright");
  check_one_line_error(r,
                       "ipend: the result qdd is not finite: M(q) is ill-conditioned "
                       "(singular in double precision: condition estimate inf > 1e+12)");
}

TEST_CASE("cli conditioning: simulate linearize and lqr warn about their starting state") {
  ScratchFolder dir("cond");
  const std::string model_file = (dir / "heavy_tip.json").string(),
                    csv = (dir / "run.csv").string();
  std::ofstream(model_file) << heavy_tip_model;
  // linearize completes (exit 0) with the warning.
  const Result lin = ipend_cli("linearize " + quote(model_file) + " --at 0,0.3,0.5");
  CHECK(lin.code == 0);
  check_one_warning(lin, "linearize", "at the operating point");
  // The others warn first; the run itself may then fail on the garbage (its own error line).
  const Result sim = ipend_cli("simulate " + quote(model_file) +
                               " --q0 0,0.3,0.5 --t-end 0.01 -q -o " + quote(csv));
  const Result lqr = ipend_cli("lqr " + quote(model_file) + " --at 0,0.3,0.5");
  // (No structured binding: Clang 14 refuses to capture one in INFO's lambda.)
  for (const std::tuple<const Result*, const char*, const char*>& c :
       {std::tuple<const Result*, const char*, const char*>{&sim, "simulate",
                                                            "at the initial state"},
        std::tuple<const Result*, const char*, const char*>{&lqr, "lqr",
                                                            "at the operating point"}}) {
    const Result* r = std::get<0>(c);
    const char* command = std::get<1>(c);
    const char* where = std::get<2>(c);
    INFO(command << " stderr: " << r->err);
    const std::vector<std::string> l = lines(r->err);
    REQUIRE(!l.empty());
    CHECK(l[0].rfind(std::string("ipend ") + command + ": warning: M(q) is ill-conditioned " +
                         where + " (",
                     0) == 0);
  }
}

TEST_CASE("cli conditioning: no example model warns at its equilibria or at random states") {
  std::mt19937 rng(3);
  ScratchFolder dir("cond");
  int files = 0;
  for (const std::filesystem::directory_entry& f :
       std::filesystem::directory_iterator(std::string(IPEND_SOURCE_DIR) + "/examples/models")) {
    if (f.path().extension() != ".json") continue;
    const std::string path = f.path().string();
    const int nv = Model<double>(load_model(path)).nv();
    json states = json::array();
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_vector(nv, 3.2, rng);
      states.push_back({{"q", std::vector<double>(q.data(), q.data() + nv)}});
    }
    const std::string states_file = (dir / "states.json").string();
    std::ofstream(states_file) << states.dump();
    std::vector<std::string> runs = {
        "eval " + quote(path) + " --q upright", "eval " + quote(path) + " --q downward",
        "eval " + quote(path) + " --states " + quote(states_file),
        "linearize " + quote(path) + " --at upright",
        "simulate " + quote(path) + " --t-end 0.05 -q -o " + quote((dir / "r.csv").string())};
    // lqr's Riccati solver has no stabilizing solution for chain10's unit weights (its own error).
    if (nv <= 4) runs.push_back("lqr " + quote(path) + " --at upright");
    for (const std::string& args : runs) {
      const Result r = ipend_cli(args);
      INFO("ipend " << args << "\nstderr: " << r.err);
      CHECK(r.code == 0);
      CHECK(r.err.empty());
    }
    ++files;
  }
  CHECK(files >= 10);
}

}  // namespace ipend_test_cli_conditioning

#endif
