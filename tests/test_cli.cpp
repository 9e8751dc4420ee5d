// SPDX-License-Identifier: MIT
// The ipend command-line tool, run as a separate process: `ipend eval` output against the
// library (plumbing) and against Bogdanov's closed form (independent); bad input gives exit code
// 2 and exactly one line on stderr.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli: not built") { ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test"); }

#else

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli {

using namespace ipend;
using namespace ipend::test;
using nlohmann::json;

namespace {

/// Runs `ipend eval <args>`.
Result eval(const std::string& args) { return ipend_cli("eval " + args); }

std::string model_path(const char* name) {
  return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

Eigen::VectorXd vector_of(const json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

Eigen::MatrixXd matrix_of(const json& j) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j[0].size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    REQUIRE(j[i].size() == j[0].size());
    m.row(static_cast<Eigen::Index>(i)) = vector_of(j[i]).transpose();
  }
  return m;
}

/// Checks one eval object's shape for a model with n links.
void check_shape(const json& j, int n) {
  REQUIRE(j.is_object());
  CHECK(j.size() == 5);
  REQUIRE(j.at("M").is_array());
  REQUIRE(j.at("M").size() == static_cast<std::size_t>(n + 1));
  for (const json& row : j.at("M")) CHECK(row.size() == static_cast<std::size_t>(n + 1));
  CHECK(j.at("h").size() == static_cast<std::size_t>(n + 1));
  CHECK(j.at("qdd").size() == static_cast<std::size_t>(n + 1));
  CHECK(j.at("kinetic").is_number());
  CHECK(j.at("potential").is_number());
}

/// The output must be one line of JSON, nothing on stderr, exit code 0.
json parse_output(const Result& r) {
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  REQUIRE(!r.out.empty());
  CHECK(r.out.find('\n') == r.out.size() - 1);
  return json::parse(r.out);
}

/// Exit code 2, nothing on stdout, exactly one line "ipend: <message>" on stderr.
void check_error(const std::string& args, const std::string& message) {
  const Result r = eval(args);
  INFO("ipend eval " << args);
  INFO("stdout: " << r.out);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.back() == '\n');
  CHECK(r.err.rfind("ipend: ", 0) == 0);
  CHECK(r.err.find(message) != std::string::npos);
}

}  // namespace

TEST_CASE("cli: eval prints M h qdd and energies exactly as the library computes them") {
  const std::string path = model_path("double_sphere.json");
  const Model<double> model(load_model(path));
  Data<double> data(model);
  const Eigen::Vector3d q(0.3, 0.1 + 0.2, -2.0 / 3.0), v(-0.5, 1.0 / 7.0, 2.5);
  const double F = -0.2;
  const json j =
      parse_output(eval(quote(path) + " --q 0.3,0.30000000000000004,-0.6666666666666666" +
                        " --v -0.5,0.14285714285714285,2.5 --force -0.2"));
  // The command line's decimal text is the shortest round trip of q and v.
  REQUIRE(q(1) == 0.30000000000000004);
  REQUIRE(v(1) == 0.14285714285714285);
  check_shape(j, 2);
  // Exact equality: the same computation, and the printed text must read back bit for bit.
  CHECK(matrix_of(j["M"]) == mass_matrix(model, data, q));
  CHECK(vector_of(j["h"]) == bias_forces(model, data, q, v));
  CHECK(vector_of(j["qdd"]) == forward_dynamics(model, data, q, v, F));
  CHECK(j["kinetic"].get<double>() == kinetic_energy(model, data, q, v));
  CHECK(j["potential"].get<double>() == potential_energy(model, data, q));
  // And the physics holds: M qdd + h = (F, 0, 0).
  const Eigen::Vector3d Q = matrix_of(j["M"]) * vector_of(j["qdd"]) + vector_of(j["h"]);
  IPEND_CHECK_CLOSE(Q, Eigen::Vector3d(F, 0, 0), 1e-12, 1e-12);
  // T = ½ vᵀ M v.
  CHECK(j["kinetic"].get<double>() ==
        doctest::Approx(0.5 * v.dot(matrix_of(j["M"]) * v)).epsilon(1e-13));
}

TEST_CASE("cli: eval of bogdanov.json matches Bogdanov's closed-form M and gravity terms") {
  // docs/MODEL.md §8, derived by hand there; independent of the library.
  const double m0 = 1.5, m1 = 0.5, m2 = 0.75, L1 = 0.5, L2 = 0.75, g = 9.81;
  const double d1 = m0 + m1 + m2, d2 = (m1 / 2 + m2) * L1, d3 = m2 * L2 / 2,
               d4 = (m1 / 3 + m2) * L1 * L1, d5 = m2 * L1 * L2 / 2, d6 = m2 * L2 * L2 / 3;
  for (const auto& [t1, t2] : {std::pair{0.0, 0.0}, std::pair{0.4, -1.3}, std::pair{3.0, 2.0}}) {
    std::ostringstream args;
    args.precision(17);
    args << quote(model_path("bogdanov.json")) << " --q 0.7," << t1 << "," << t2;
    const json j = parse_output(eval(args.str()));
    check_shape(j, 2);
    Eigen::Matrix3d M;
    M << d1, d2 * std::cos(t1), d3 * std::cos(t2), d2 * std::cos(t1), d4, d5 * std::cos(t1 - t2),
        d3 * std::cos(t2), d5 * std::cos(t1 - t2), d6;
    // v = 0 by default, no friction: h is the gravity vector.
    const Eigen::Vector3d G(0.0, -(m1 / 2 + m2) * L1 * g * std::sin(t1),
                            -m2 * L2 * g / 2 * std::sin(t2));
    IPEND_CHECK_CLOSE(matrix_of(j["M"]), M, 1e-14, 1e-13);
    IPEND_CHECK_CLOSE(vector_of(j["h"]), G, 1e-13, 1e-13);
    // Potential energy from the rod CoG heights: V = g (m1 L1/2 cos t1 + m2 (L1 cos t1 + L2/2 cos
    // t2)).
    const double V =
        g * (m1 * L1 / 2 * std::cos(t1) + m2 * (L1 * std::cos(t1) + L2 / 2 * std::cos(t2)));
    CHECK(j["potential"].get<double>() == doctest::Approx(V).epsilon(1e-13));
    CHECK(j["kinetic"].get<double>() == 0.0);
  }
}

TEST_CASE("cli: eval --force is the cart acceleration for input: acceleration models") {
  const std::string path = write_temp("accel.json", R"({"input": "acceleration",
    "cart": {"mass": 1.5}, "links": [{"mass": 0.5, "length": 0.5}]})");
  const json j = parse_output(eval(quote(path) + " --q 0,0.2 --force 1.25"));
  check_shape(j, 1);
  CHECK(j["qdd"][0].get<double>() == 1.25);
  // Link row of a rod on an accelerating cart, top/cw (docs/MODEL.md §8 with n = 1):
  // (m L²/3) θ̈ + (m L/2) cos θ ẍ − (m L/2) g sin θ = 0.
  const double m = 0.5, L = 0.5, g = 9.81, t = 0.2;
  const double tdd =
      (m * L / 2 * g * std::sin(t) - m * L / 2 * std::cos(t) * 1.25) / (m * L * L / 3);
  CHECK(j["qdd"][1].get<double>() == doctest::Approx(tdd).epsilon(1e-13));
  std::filesystem::remove(path);
}

TEST_CASE("cli: eval --states gives one object per state - equal to single evaluations") {
  const std::string model = quote(model_path("double.json"));
  const std::string states = write_temp("states.json", R"([
    {"q": [0, 0.1, -0.2], "v": [0.5, 0, 1], "force": 0.2},
    {"q": [1, 3.0, 2]},
    {"q": [-1, 0, 0], "force": -3}
  ])");
  const json all = parse_output(eval(model + " --states " + quote(states)));
  REQUIRE(all.is_array());
  REQUIRE(all.size() == 3);
  for (const json& j : all) check_shape(j, 2);
  CHECK(all[0] == parse_output(eval(model + " --q 0,0.1,-0.2 --v 0.5,0,1 --force 0.2")));
  CHECK(all[1] == parse_output(eval(model + " --q 1,3.0,2")));
  CHECK(all[2] == parse_output(eval(model + " --q=-1,0,0 --force -3")));
  CHECK(parse_output(eval(model + " --states - < " + quote(states))).size() == 3);
  const std::string empty = write_temp("empty.json", "[]");
  CHECK(parse_output(eval(model + " --states " + quote(empty))) == json::array());
  std::filesystem::remove(states);
  std::filesystem::remove(empty);
}

TEST_CASE("cli: eval on bad input exits 2 with one line on stderr") {
  const std::string model = model_path("bogdanov.json");
  const std::string m = quote(model);
  check_error(m + " --q 0,0.1", "--q: expected 3 numbers (x and 2 angles), got 2");
  check_error(m + " --q 0,0.1,0.2,0.3", "--q: expected 3 numbers (x and 2 angles), got 4");
  check_error(quote(model_path("single.json")) + " --q 0",
              "--q: expected 2 numbers (x and 1 angle), got 1");
  check_error(m + " --q 0,0,0 --v 1",
              "--v: expected 3 numbers (the rates of x and 2 angles), got 1");
  check_error(m + " --q 0,abc,1", "--q: 'abc' is not a number");
  check_error(m + " --q 0,,1", "--q: empty item in '0,,1'");
  check_error(m + " --q 0,1.5x,1", "--q: '1.5x' is not a number");
  check_error(m + " --q 0,nan,1", "--q: 'nan' is not a finite number");
  check_error(m + " --q 0,1e400,1", "--q: '1e400' is beyond the range of a double");
  check_error(m + " --q 0,0,0 --force abc", "--u: 'abc' is not a number");
  check_error(m + " --q 0,0,0 --v 1e300,1e300,1e300", "is not finite");
  check_error(m, "give the state with --q");
  check_error(m + " --q 0,0,0 --states x.json", "--q: cannot be combined with --states");
  check_error(m + " --force 1 --states x.json", "--u: cannot be combined with --states");
  check_error(m + " --states /nonexistent/states.json", "/nonexistent/states.json: cannot open");
  check_error("/nonexistent/model.json --q 0,0,0", "/nonexistent/model.json: cannot open");
  check_error(m + " --q 0,0,0 --colour red", "colour");
  check_error("--q 0,0,0", "model is required");

  const std::string bad = write_temp("bad.json", R"({"cart": {"mass": 1.5},
    "links": [{"mass": 0.5, "length": 0.5}, {"mass": -0.2, "length": 0.75}]})");
  check_error(quote(bad) + " --q 0,0,0", bad + ": links[1].mass: must be > 0, got -0.2");
  const std::string broken =
      write_temp("broken.json", "{\"cart\": {\"mass\": 1.5},\n  \"links\": [}");
  check_error(quote(broken) + " --q 0,0,0", broken + ": invalid JSON at line 2, column 13: ");
  // A point mass on the pivot would make M singular: the model is rejected, naming the link.
  const std::string singular = write_temp("singular.json", R"({"cart": {"mass": 1},
    "links": [{"mass": 1, "length": 1, "com": 0, "inertia": 0}]})");
  check_error(quote(singular) + " --q 0,0.1", "links[0]: has no moment of inertia about its pivot");
  const std::string states = write_temp("states.json", R"([{"q": [0, 0, 0]}, {"q": [0, 0]}])");
  check_error(m + " --states " + quote(states),
              states + ": states[1].q: expected 3 numbers (x and 2 angles), got 2");
  std::ofstream(states) << R"([{"q": [0, "a", 0]}])";
  check_error(m + " --states " + quote(states),
              states + ": states[0].q[1]: expected a number, got string");
  std::ofstream(states) << R"([{"q": [0, 0, 0], "u": 1}])";
  check_error(m + " --states " + quote(states), states + ": states[0].u: unknown field");
  std::ofstream(states) << R"({"q": [0, 0, 0]})";
  check_error(m + " --states " + quote(states),
              states + ": states: expected an array of states, got object");
  std::ofstream(states) << R"([{"q": [0, 0, 0], "v": [1e300, 1e300, 1e300]}])";
  check_error(m + " --states " + quote(states), states + ": states[0]: the result");
  for (const std::string& p : {bad, broken, singular, states}) std::filesystem::remove(p);
}

TEST_CASE("cli: eval --help exits 0 and documents the options") {
  const Result r = ipend_cli("eval --help");
  CHECK(r.code == 0);
  CHECK(r.err.empty());
  for (const char* word :
       {"Usage", "--q", "--v", "--force", "--states", "default all 0", "acceleration"})
    CHECK_MESSAGE(r.out.find(word) != std::string::npos, word);
  const Result top = ipend_cli("--help");
  CHECK(top.code == 0);
  CHECK(top.out.find("eval") != std::string::npos);
}

#endif

}  // namespace ipend_test_cli
