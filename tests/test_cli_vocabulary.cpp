// SPDX-License-Identifier: MIT
// One vocabulary across the `ipend` subcommands (docs/CLI.md): options take one value each,
// states by name or number list, aliases, clear errors before anything is written, no clobbered
// files, file errors with their reason, model size limits, selected fields, clean JSON.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli vocabulary: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#ifdef IPEND_HAVE_MUJOCO
#include <mujoco/mujoco.h>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_vocabulary {
#endif

using namespace ipend::test;

namespace {

std::string model_path(const char* name) {
  return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name;
}

int lines(const std::string& s) {
  int n = 0;
  for (char ch : s) n += ch == '\n';
  return n;
}

/// Exit code 2, one line on stderr holding `expected`, nothing on stdout.
void refused(const Result& r, const std::string& expected) {
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.rfind("ipend: ", 0) == 0);
  CHECK(r.err.find(expected) != std::string::npos);
  CHECK(r.out.empty());
}

/// The rows of a CSV as text cells.
std::vector<std::vector<std::string> > cells(const std::string& text) {
  std::vector<std::vector<std::string> > rows;
  std::istringstream in(text);
  std::string line, cell;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::istringstream r(line);
    while (std::getline(r, cell, ',')) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

/// A model file of `links` equal links (0.1 kg, 0.1 m) in the given frame and input.
std::string chain_file(int links, const std::string& name, const std::string& extra = "") {
  const std::string path = temp_path(name);
  std::ofstream f(path);
  f << "{" << extra << "\"cart\": {\"mass\": 1}, \"links\": [";
  for (int i = 0; i < links; ++i) f << (i ? "," : "") << "{\"mass\": 0.1, \"length\": 0.1}";
  f << "]}";
  return path;
}

}  // namespace

TEST_CASE("cli: simulate options take one value each - the model after --q0 stays the model") {
  // CLI11 list options used to take every following word, the model path too.
  const Result r = ipend_cli("simulate --t-end 0.02 --dt 0.01 --q0 0,0.05 " +
                             quote(model_path("single.json")) + " -q");
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const auto rows = cells(r.out);
  REQUIRE(rows.size() == 4);  // header, t = 0, 0.01, 0.02
  CHECK(rows[1][2] == "0.05");
  // Each of --pulse, --step, --sine takes one list; repeated, they add up. The simplified cart
  // (m0 + m1 = 0.7 kg) under 0.7 N + 0.7 N from t = 0: x = (1.4 / 0.7) t^2 / 2 = 0.25 m at 0.5 s.
  const std::string simplified = temp_path("simplified.json");
  std::ofstream(simplified)
      << R"({"simplified": true, "cart": {"mass": 0.5}, "links": [{"mass": 0.2, "length": 0.5}]})";
  const Result twice = ipend_cli("simulate " + quote(simplified) +
                                 " --t-end 0.5 --dt 0.25 --pulse 0.7,0,1 --pulse 0.7,0,1 -q");
  INFO("stderr: " << twice.err);
  REQUIRE(twice.code == 0);
  const auto t = cells(twice.out);
  REQUIRE(t.size() == 4);
  CHECK(std::stod(t[3][1]) == doctest::Approx(0.25).epsilon(1e-12));
  std::filesystem::remove(simplified);
}

TEST_CASE("cli: a state by name or with pi is the equilibrium in the model's frame") {
  // In a bottom frame theta = 0 hangs down: upright is theta = pi.
  const std::string bottom = chain_file(
      1, "bottom.json", "\"frame\": {\"reference\": \"bottom\", \"direction\": \"ccw\"},");
  const double pi = std::acos(-1.0);
  const Result at = ipend_cli("simulate " + quote(bottom) + " --t-end 0.01 --at upright -q");
  INFO("stderr: " << at.err);
  REQUIRE(at.code == 0);
  CHECK(std::stod(cells(at.out)[1][2]) == pi);
  const Result q0 = ipend_cli("simulate " + quote(bottom) + " --t-end 0.01 --q0 0,pi/2 -q");
  REQUIRE(q0.code == 0);
  CHECK(std::stod(cells(q0.out)[1][2]) == pi / 2);
  const Result named = ipend_cli("simulate " + quote(bottom) + " --t-end 0.01 --q0 upright -q");
  REQUIRE(named.code == 0);
  CHECK(named.out == at.out);
  // eval and linearize read the same names and numbers.
  const Result e1 = ipend_cli("eval " + quote(bottom) + " --q upright");
  const Result e2 = ipend_cli("eval " + quote(bottom) + " --q 0,pi");
  REQUIRE(e1.code == 0);
  CHECK(e1.out == e2.out);
  const Result l1 = ipend_cli("linearize " + quote(bottom) + " --at 0,pi");
  const Result l2 = ipend_cli("linearize " + quote(bottom) + " --at upright");
  REQUIRE(l1.code == 0);
  // The same point; only the named one says which equilibrium it is.
  nlohmann::json j1 = nlohmann::json::parse(l1.out), j2 = nlohmann::json::parse(l2.out);
  CHECK(j2["equilibrium"] == "upright");
  j2.erase("equilibrium");
  CHECK(j1 == j2);
  refused(ipend_cli("simulate " + quote(bottom) + " --t-end 1 --at sideways"), "--at");
  std::filesystem::remove(bottom);
}

TEST_CASE("cli: old option spellings are aliases of the new ones") {
  const std::string single = quote(model_path("single.json"));
  const Result u = ipend_cli("eval " + single + " --q 0,0.1 --u 0.5");
  const Result force = ipend_cli("eval " + single + " --q 0,0.1 --force 0.5");
  REQUIRE(u.code == 0);
  CHECK(u.out == force.out);
  CHECK(u.out != ipend_cli("eval " + single + " --q 0,0.1").out);
  const Result ts = ipend_cli("linearize " + single + " --sample-time 0.01");
  const Result dt = ipend_cli("linearize " + single + " --dt 0.01");
  REQUIRE(ts.code == 0);
  CHECK(ts.out == dt.out);
  CHECK(nlohmann::json::parse(ts.out)["dt"] == 0.01);
  const Result spaces = ipend_cli("eval " + single + " --q '0 0.1' --u 0.5");
  CHECK(spaces.out == u.out);
}

TEST_CASE("cli: --q and --v name a state in every command that takes one") {
  const std::string single = quote(model_path("single.json"));
  // eval: --at is --q.
  const Result q = ipend_cli("eval " + single + " --q downward");
  REQUIRE(q.code == 0);
  CHECK(q.out == ipend_cli("eval " + single + " --at downward").out);
  CHECK(q.out != ipend_cli("eval " + single + " --q upright").out);
  // linearize: --q is --at.
  const Result at = ipend_cli("linearize " + single + " --at downward");
  REQUIRE(at.code == 0);
  CHECK(at.out == ipend_cli("linearize " + single + " --q downward").out);
  CHECK(at.out != ipend_cli("linearize " + single).out);
  // simulate: --q and --v are --q0 and --v0.
  const std::string run = " --t-end 0.2 --dt 0.1 -q";
  const Result q0 = ipend_cli("simulate " + single + run + " --q0 0,0.1 --v0 0.2,0");
  REQUIRE(q0.code == 0);
  CHECK(q0.out == ipend_cli("simulate " + single + run + " --q 0,0.1 --v 0.2,0").out);
  CHECK(q0.out != ipend_cli("simulate " + single + run + " --q 0,0.1").out);
}

TEST_CASE("cli: simulate refuses options that do not apply and warns about inputs after the end") {
  const std::string single = quote(model_path("single.json"));
  refused(ipend_cli("simulate " + single + " --t-end 1 --stepper rk4 --rtol 1e-6"), "--rtol");
  refused(ipend_cli("simulate " + single + " --t-end 1 --stepper rk4 --atol 1e-6"), "--atol");
  refused(ipend_cli("simulate " + single + " --t-end 1 --stepper dopri5 --h 0.01"), "--h");
  refused(ipend_cli("simulate " + single + " --t-end 1 --h 0.01"), "rk4's step");
  refused(ipend_cli("simulate " + single + " --t-end 1 --pulse 1,2"), "--pulse: expected 3");
  const Result late = ipend_cli("simulate " + single + " --t-end 1 --pulse 1,2,3 -q");
  INFO("stderr: " << late.err);
  CHECK(late.code == 0);
  CHECK(lines(late.err) == 1);
  CHECK(late.err.find("--pulse 1,2,3 starts at t = 2 s") != std::string::npos);
  CHECK(late.err.find("no effect") != std::string::npos);
  // Without the pulse the same run: the pulse did nothing, as the warning says.
  CHECK(late.out == ipend_cli("simulate " + single + " --t-end 1 -q").out);
}

TEST_CASE("cli: lqr refuses an operating point that is not an equilibrium") {
  const std::string single = quote(model_path("single.json"));
  const Result off = ipend_cli("lqr " + single + " --at 0,0.1");
  refused(off, "not an equilibrium");
  CHECK(off.err.find("zdot = [") != std::string::npos);
  // The upright given by numbers is an equilibrium (top frame: theta = 0).
  CHECK(ipend_cli("lqr " + single + " --at 0,0").code == 0);
  CHECK(ipend_cli("lqr " + single + " --at upright").code == 0);
  // A moving cart is not a rest point either.
  refused(ipend_cli("lqr " + single + " --v 1,0"), "not an equilibrium");
}

TEST_CASE("cli: bad arguments are refused before anything is written and name the option") {
  const std::string single = quote(model_path("single.json"));
  const std::string out = temp_path("nan.csv");
  refused(ipend_cli("simulate " + single + " --t-end 1 --q0 0,nan"), "--q0: 'nan'");
  refused(ipend_cli("simulate " + single + " --t-end 1 --v0 0,inf -o " + quote(out)), "--v0");
  CHECK_FALSE(std::filesystem::exists(out));
  refused(ipend_cli("simulate " + single + " --t-end 1 --q0 0,0,0"), "--q0: expected 2 numbers");
  refused(ipend_cli("eval " + single + " --q 0,,1"), "--q: empty item in '0,,1'");
  refused(ipend_cli("linearize " + single + " --at 0,1e999"), "--at: '1e999'");
  refused(ipend_cli("lqr " + single + " --q-diag 1,1,x,1"), "--q-diag: 'x'");
}

TEST_CASE("cli: a run that diverges leaves no CSV and a fixed-step run gets no tolerance hint") {
  // rk4 with 1 s steps on a pendulum whose period is about 1 s blows up to inf within a few steps.
  const std::string out = temp_path("diverged.csv");
  const Result r =
      ipend_cli("simulate " + quote(model_path("single.json")) +
                " --t-end 1000 --dt 1 --stepper rk4 --h 1 --v0 0,50 -q -o " + quote(out));
  refused(r, "non-finite");
  CHECK(r.err.find("tolerance") == std::string::npos);
  CHECK(r.err.find("--h") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));
  CHECK_FALSE(std::filesystem::exists(out + ".partial"));
}

TEST_CASE("cli: -o naming the model file is refused and the model is kept") {
  const std::string model = temp_path("keep.json");
  std::filesystem::copy_file(model_path("double.json"), model,
                             std::filesystem::copy_options::overwrite_existing);
  const std::string before = slurp(model);
  refused(ipend_cli("simulate " + quote(model) + " --t-end 0.1 -q -o " + quote(model)),
          "refusing to overwrite");
  refused(ipend_cli("export-mjcf " + quote(model) + " -o " + quote(model)),
          "refusing to overwrite");
  refused(ipend_cli("equations " + quote(model) + " -o " + quote(model)), "refusing to overwrite");
  CHECK(slurp(model) == before);
  std::filesystem::remove(model);
}

TEST_CASE("cli: file errors name the reason the same way in every subcommand - means stdin") {
  const std::string missing = temp_path("nosuch.json");
  for (const std::string& command :
       {"eval " + quote(missing) + " --q 0,0", "simulate " + quote(missing) + " --t-end 1",
        "linearize " + quote(missing), "lqr " + quote(missing), "equilibria " + quote(missing),
        "export-mjcf " + quote(missing), "equations " + quote(missing),
        "swingup " + quote(missing) + " --t-final 1 --u-max 1 --x-max 1"}) {
    CAPTURE(command);
    const Result r = ipend_cli(command);
    refused(r, missing + ": cannot open: No such file or directory");
  }
  const std::string single = model_path("single.json");
  const Result file = ipend_cli("eval " + quote(single) + " --q 0,0.1");
  const Result in = ipend_cli("eval - --q 0,0.1 < " + quote(single));
  REQUIRE(file.code == 0);
  CHECK(in.out == file.out);
  refused(ipend_cli("eval - --q 0,0.1 < /dev/null"), "<stdin>: ");
}

TEST_CASE("cli: a model beyond the link limit is one clear line - never bad_alloc") {
  // One past the limit in every command that loads a model; 100 000 links (the size that used to
  // print std::bad_alloc) in eval only: parsing it thrice costs ~8 s under the sanitizers.
  for (int n : {5001, 100000}) {
    CAPTURE(n);
    const std::string big = chain_file(n, "big.json");
    std::vector<std::string> commands{"eval " + quote(big) + " --q 0,0"};
    if (n == 5001) {
      commands.push_back("linearize " + quote(big));
      commands.push_back("simulate " + quote(big) + " --t-end 1");
    }
    for (const std::string& command : commands) {
      const Result r = ipend_cli(command);
      refused(r, "at most 5000");
      CHECK(r.err.find("bad_alloc") == std::string::npos);
    }
    std::filesystem::remove(big);
  }
}

TEST_CASE("cli: a wrong --q length of a 5000-link model is reported before the workspace") {
#if IPEND_UNDER_ASAN
  skip_test("AddressSanitizer reserves more address space than the 300 MB limit of this test");
#else
  // Data of 5000 links holds two dense 5001 x 5001 matrices (400 MB): under a 300 MB address
  // space limit the run can only report the length if it checks before building them.
  const std::string big = chain_file(5000, "big5000.json");
  const std::string err = temp_path("ulimit.err");
  const std::string command = "sh -c " +
                              quote("ulimit -v 300000; exec \"$0\" eval \"$1\" --q 0,0 2>\"$2\"") +
                              " " + quote(IPEND_CLI) + " " + quote(big) + " " + quote(err);
  const int status = std::system(command.c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(slurp(err) == "ipend: --q: expected 5001 numbers (x and 5000 angles), got 2\n");
  // A valid state needs the workspace: out of memory is one line, not std::bad_alloc.
  const std::string valid =
      "sh -c " + quote("ulimit -v 300000; exec \"$0\" eval \"$1\" --q upright 2>\"$2\"") + " " +
      quote(IPEND_CLI) + " " + quote(big) + " " + quote(err);
  const int oom = std::system(valid.c_str());
  CHECK(WIFEXITED(oom));
  CHECK(WEXITSTATUS(oom) == 2);
  const std::string message = slurp(err);
  CHECK(message.rfind("ipend: out of memory: ", 0) == 0);
  CHECK(lines(message) == 1);
  CHECK(message.find("bad_alloc") == std::string::npos);
  std::filesystem::remove(err);
  std::filesystem::remove(big);
#endif
}

TEST_CASE("cli: eval --fields prints only the chosen fields with the full output's values") {
  const std::string dbl = quote(model_path("double.json"));
  const Result all = ipend_cli("eval " + dbl + " --q 0,0.1,-0.2 --v 0,0,0.5 --derivatives");
  const Result some =
      ipend_cli("eval " + dbl + " --q 0,0.1,-0.2 --v 0,0,0.5 --fields qdd,kinetic,dqdd_du");
  INFO("stderr: " << some.err);
  REQUIRE(all.code == 0);
  REQUIRE(some.code == 0);
  const nlohmann::json a = nlohmann::json::parse(all.out), s = nlohmann::json::parse(some.out);
  CHECK(s.size() == 3);
  CHECK(s["qdd"] == a["qdd"]);
  CHECK(s["kinetic"] == a["kinetic"]);
  CHECK(s["dqdd_du"] == a["dqdd_du"]);
  refused(ipend_cli("eval " + dbl + " --q 0,0,0 --fields qdd,mass"), "--fields: 'mass'");
}

TEST_CASE(
    "cli: eval warns before printing megabytes to a terminal and linearize shows its stages") {
  // 600 links: M alone is 601^2 numbers, 7 MB of text, beyond the 4 MB warning threshold (and
  // a third of 1000 links' printing time under the sanitizers).
  const std::string chain = chain_file(600, "chain600.json");
  const std::string typescript = temp_path("typescript");
  // script(1) runs the command on a pseudo-terminal: stdout is a terminal there.
  const std::string command = "script -qec " +
                              quote(std::string(IPEND_CLI) + " eval " + chain + " --q upright") +
                              " " + quote(typescript) + " >/dev/null 2>&1";
  REQUIRE(std::system(command.c_str()) == 0);
  const std::string seen = slurp(typescript);
  CHECK(seen.find("ipend eval: printing ") != std::string::npos);
  CHECK(seen.find("MB to the terminal; --fields") != std::string::npos);
  // Redirected, the same output comes without the warning.
  const Result file = ipend_cli("eval " + quote(chain) + " --q upright");
  REQUIRE(file.code == 0);
  CHECK(file.err.empty());
  CHECK(file.out.size() > (4u << 20));
  const Result small = ipend_cli("eval " + quote(chain) + " --q upright --fields kinetic");
  CHECK(small.out == "{\"kinetic\":0.0}\n");
  std::filesystem::remove(typescript);
  std::filesystem::remove(chain);
  // linearize: stages on stderr with --progress, none by default when stderr is not a terminal.
  const std::string mid = chain_file(50, "chain50.json");
  const Result quiet = ipend_cli("linearize " + quote(mid) + " --sample-time 0.01");
  REQUIRE(quiet.code == 0);
  CHECK(quiet.err.empty());
  const Result staged = ipend_cli("linearize " + quote(mid) + " --progress --sample-time 0.01");
  REQUIRE(staged.code == 0);
  CHECK(staged.err.find("ipend: linearize: derivatives of a 50-link model ...") !=
        std::string::npos);
  CHECK(staged.err.find("zoh discretization") != std::string::npos);
  CHECK(staged.err.find("eigenvalues and controllability") != std::string::npos);
  CHECK(staged.out == quiet.out);
  const std::string single = quote(model_path("single.json"));
  const Result lqr = ipend_cli("lqr " + single + " --progress");
  REQUIRE(lqr.code == 0);
  CHECK(lqr.err.find("ipend: lqr: Riccati equation") != std::string::npos);
  CHECK(ipend_cli("lqr " + single).err.empty());
  std::filesystem::remove(mid);
}

TEST_CASE("cli: export-mjcf warns beyond MuJoCo's nesting limit and for acceleration input") {
  const std::string xml = temp_path("chain.xml");
  for (int n : {95, 96}) {
    CAPTURE(n);
    const std::string chain = chain_file(n, "chain.json");
    const Result r = ipend_cli("export-mjcf " + quote(chain) + " -o " + quote(xml));
    REQUIRE(r.code == 0);
    const bool warned = r.err.find("MuJoCo will refuse this file") != std::string::npos;
    CHECK(warned == (n > 95));
#ifdef IPEND_HAVE_MUJOCO
    // MuJoCo itself: the file it refuses is the one the warning is about.
    char error[1000] = "";
    mjModel* m = mj_loadXML(xml.c_str(), nullptr, error, sizeof error);
    CHECK((m == nullptr) == warned);
    if (m) mj_deleteModel(m);
#endif
    std::filesystem::remove(chain);
  }
  const Result accel = ipend_cli("export-mjcf " + quote(model_path("triple_ilmenau.json")));
  REQUIRE(accel.code == 0);
  CHECK(accel.err.find("cart acceleration") != std::string::npos);
  CHECK(ipend_cli("export-mjcf " + quote(model_path("double.json"))).err.empty());
  std::filesystem::remove(xml);
}

TEST_CASE("cli: sample times are the decimal grid t0 + k dt in shortest form") {
  const std::string single = quote(model_path("single.json"));
  const auto times = [&](const std::string& args) {
    const Result r = ipend_cli("simulate " + single + " " + args + " -q");
    REQUIRE(r.code == 0);
    std::vector<std::string> t;
    const auto rows = cells(r.out);
    for (std::size_t k = 1; k < rows.size(); ++k) t.push_back(rows[k][0]);
    return t;
  };
  CHECK(times("--t-end 0.5 --dt 0.1") ==
        std::vector<std::string>{"0", "0.1", "0.2", "0.3", "0.4", "0.5"});
  CHECK(times("--t-end 1 --dt 0.3") == std::vector<std::string>{"0", "0.3", "0.6", "0.9", "1"});
  CHECK(times("--t-end 0.07 --dt 0.01").at(7) == "0.07");
}

TEST_CASE("cli: JSON output has no -0 and --pretty indents the same document") {
  const std::string single = quote(model_path("single.json"));
  const Result r = ipend_cli("linearize " + single + " --at=-0,-0 --v=-0,-0 --u=-0");
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("-0.0") == std::string::npos);
  CHECK(r.out.find("\"q\":[0.0,0.0]") != std::string::npos);
  for (const std::string& command : {"linearize " + single, "lqr " + single, "equilibria " + single,
                                     "eval " + single + " --q 0,0.1"}) {
    CAPTURE(command);
    const Result flat = ipend_cli(command), pretty = ipend_cli(command + " --pretty");
    REQUIRE(pretty.code == 0);
    CHECK(lines(flat.out) == 1);
    CHECK(lines(pretty.out) > 3);
    CHECK(pretty.out.find("\n  ") != std::string::npos);
    CHECK(nlohmann::json::parse(pretty.out) == nlohmann::json::parse(flat.out));
  }
}

TEST_CASE(
    "cli: simulate --help says how errors end and gives an example and the acceleration input") {
  const Result r = ipend_cli("simulate --help");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("Errors: one line on stderr, exit code 2") != std::string::npos);
  CHECK(r.out.find("Example: ipend simulate ") != std::string::npos);
  CHECK(r.out.find("cart accelerations [m/s^2] for models with \"input\": \"acceleration\"") !=
        std::string::npos);
}

#endif

}  // namespace ipend_test_cli_vocabulary
