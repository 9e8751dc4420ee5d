// SPDX-License-Identifier: MIT
// `ipend swingup` and the closed loops of `ipend simulate` (--controller, --lqr, --u-table) run
// as separate processes: the plan file swings the pendulum up when replayed, limits hold in
// every row, and bad input gives exit code 2 with one line on stderr and no file.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli swingup: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <ipend/control/equilibria.hpp>
#include <sstream>
#include <string>
#include <vector>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_swingup {

using namespace ipend;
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

const char* kSingle = "--t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35";

}  // namespace

TEST_CASE("cli: swingup writes a plan that simulate --controller replays to upright") {
  const std::string plan = temp_path("plan.csv"), run = temp_path("run.csv");
  const std::string model = model_path("quanser_ip02.json");
  const Result s = ipend_cli("swingup " + quote(model) + " " + kSingle + " -o " + quote(plan));
  INFO("stderr: " << s.err);
  REQUIRE(s.code == 0);
  CHECK(s.err.find("converged in") != std::string::npos);
  const CsvTable p = read_csv_table(slurp(plan));
  CHECK(p.header == std::vector<std::string>{"t", "x", "theta1", "x_dot", "theta1_dot", "u", "k0",
                                             "k1", "k2", "k3"});
  REQUIRE(p.rows.size() == 150 + 250);
  CHECK(p.rows[0][0] == 0.0);
  CHECK(p.rows[0][2] == doctest::Approx(EIGEN_PI));  // hanging (top/ccw frame: θ = π)
  CHECK(p.rows[399][0] == doctest::Approx(7.98));
  for (const std::vector<double>& r : p.rows) CHECK(std::abs(r[5]) <= 0.9 * 8.6);

  const Result sim = ipend_cli("simulate " + quote(model) + " --controller " + quote(plan) +
                               " --u-max 8.6 -o " + quote(run));
  INFO("simulate stderr: " << sim.err);
  REQUIRE(sim.code == 0);
  CHECK(sim.err.find("peak |u|") != std::string::npos);
  const CsvTable r = read_csv_table(slurp(run));
  const std::size_t x = r.column("x"), th = r.column("theta1"), xd = r.column("x_dot"),
            thd = r.column("theta1_dot"), f = r.column("force");
  CHECK(r.rows.back()[0] == doctest::Approx(8.0));
  for (const std::vector<double>& row : r.rows) {
    CHECK(std::abs(row[static_cast<std::size_t>(x)]) <= 0.35);
    CHECK(std::abs(row[static_cast<std::size_t>(f)]) <= 8.6);  // force input: force = u
  }
  const std::vector<double>& end = r.rows.back();
  CHECK(std::abs(wrap_angle(end[static_cast<std::size_t>(th)])) < 0.01);
  CHECK(std::abs(end[static_cast<std::size_t>(xd)]) < 0.05);
  CHECK(std::abs(end[static_cast<std::size_t>(thd)]) < 0.05);

  // A start 0.02 rad off is still brought up by the plan's feedback.
  const Result off = ipend_cli("simulate " + quote(model) + " --controller " + quote(plan) +
                               " --u-max 8.6 --q0 0,3.1216 -q -o " + quote(run));
  REQUIRE(off.code == 0);
  CHECK(std::abs(wrap_angle(
            read_csv_table(slurp(run)).rows.back()[static_cast<std::size_t>(th)])) < 0.01);

  // The plan's u column replayed open loop (--u-table) follows the plan's states at first.
  const Result open =
      ipend_cli("simulate " + quote(model) + " --u-table " + quote(plan) +
                " --q0 0,3.141592653589793 --t-end 0.5 --dt 0.02 --rtol 1e-11 --atol 1e-12 -q -o " +
                quote(run));
  REQUIRE(open.code == 0);
  const CsvTable o = read_csv_table(slurp(run));
  REQUIRE(o.rows.size() == 26);
  double worst = 0;
  for (std::size_t k = 0; k < o.rows.size(); ++k)
    for (std::size_t i = 1; i <= 4; ++i)
      worst = std::max(worst, std::abs(o.rows[k][i] - p.rows[k][i]));
  INFO("open-loop replay: max |z - z*| = " << worst);
  CHECK(worst < 1e-3);
  std::filesystem::remove(plan);
  std::filesystem::remove(run);
}

TEST_CASE("cli: simulate --lqr balances the single pendulum from 0.1 rad within the force limit") {
  const std::string run = temp_path("lqr.csv");
  const Result r = ipend_cli("simulate " + quote(model_path("single.json")) +
                             " --lqr --at upright --q-diag 10,100,1,1 --r 0.1 --u-max 20 "
                             "--sample-time 0.01 --q0 0,0.1 --t-end 6 -o " +
                             quote(run));
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const CsvTable c = read_csv_table(slurp(run));
  const std::vector<double>& end = c.rows.back();
  CHECK(std::abs(end[1]) < 0.01);
  CHECK(std::abs(end[2]) < 0.001);
  double peak = 0;
  for (const std::vector<double>& row : c.rows) peak = std::max(peak, std::abs(row[5]));
  CHECK(peak <= 20.0);
  CHECK(peak > 1.0);  // it did act
  std::filesystem::remove(run);
}

TEST_CASE("cli: swingup reports every start and gives the same plan on 1 thread and on all") {
  // The single pendulum: its four starts converge, the zero input's is the least effort (the
  // double's multi-start, with a start over its budget, is checked in test_trajectory.cpp; here
  // it would cost a minute of the instrumented CLI).
  const std::string model = model_path("quanser_ip02.json");
  const std::string args = std::string(" ") + kSingle + " --hold 0";
  const std::string a = temp_path("plan_a.csv"), b = temp_path("plan_b.csv"), c = temp_path("plan_c.csv");
  const Result one = ipend_cli("swingup " + quote(model) + args + " --threads 1 -o " + quote(a));
  const Result all = ipend_cli("swingup " + quote(model) + args + " -o " + quote(b));
  REQUIRE(one.code == 0);
  REQUIRE(all.code == 0);
  CHECK(slurp(a) == slurp(b));
  CHECK(one.err.substr(one.err.find('\n')) == all.err.substr(all.err.find('\n')));
  INFO("stderr: " << all.err);
  // The summary line, then one line per start (zero input, smooth path, pump +, pump -), one of
  // them the plan's.
  CHECK(lines(all.err) == 5);
  CHECK(all.err.find("start 1 (zero input): converged") != std::string::npos);
  CHECK(all.err.find("start 2 (smooth path): converged") != std::string::npos);
  CHECK(all.err.find("start 3 (pump +)") != std::string::npos);
  CHECK(all.err.find("start 4 (pump -)") != std::string::npos);
  std::size_t chosen = 0;
  for (std::size_t at = all.err.find("(the plan)"); at != std::string::npos;
       at = all.err.find("(the plan)", at + 1))
    ++chosen;
  CHECK(chosen == 1);
  // --single-start: the run from u = 0 alone, no start lines; here the zero input's start wins
  // the multi-start, so it is the same plan.
  const Result single = ipend_cli("swingup " + quote(model) + args + " --single-start -o " + quote(c));
  REQUIRE(single.code == 0);
  CHECK(lines(single.err) == 1);
  CHECK(all.err.find("start 1 (zero input): converged") <
        all.err.find("(the plan)"));
  CHECK(all.err.find("(the plan)") < all.err.find("start 2 ("));
  CHECK(slurp(c) == slurp(b));
}

TEST_CASE("cli: swingup and simulate closed loops refuse bad input with one line and no file") {
  const std::string model = model_path("quanser_ip02.json"), plan = temp_path("plan.csv");
  auto refused = [](const Result& r, const std::string& expected) {
    INFO("stderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find(expected) != std::string::npos);
  };
  // Unreachable: no file, the best final-state error in the message.
  refused(ipend_cli("swingup " + quote(model) +
                    " --t-final 0.5 --dt 0.02 --u-max 8.6 --x-max "
                    "0.35 -o " +
                    quote(plan)),
          "best final-state error");
  CHECK_FALSE(std::filesystem::exists(plan));
  CHECK_FALSE(std::filesystem::exists(plan + ".partial"));
  refused(ipend_cli("swingup " + quote(model) + " --t-final 0 --u-max 8.6 --x-max 0.35"),
          "--t-final: must be > 0");
  // The sample time has the CLI's one name (docs/CLI.md), --dt kept as its alias.
  refused(ipend_cli("swingup " + quote(model) +
                    " --t-final 3 --sample-time 0 --u-max 8.6 --x-max 0.35"),
          "--sample-time: must be > 0");
  refused(ipend_cli("swingup " + quote(model) + " --t-final 3 --dt -1 --u-max 8.6 --x-max 0.35"),
          "--sample-time: must be > 0");
  refused(ipend_cli("swingup " + quote(model) + " --t-final 3 --dt 0.02 --u-max -1 --x-max 0.35"),
          "--u-max: must be > 0, got -1");
  refused(ipend_cli("swingup " + quote(model) + " --t-final 3 --dt 0.02 --u-max 8.6 --x-max nan"),
          "--x-max");
  refused(ipend_cli("swingup " + quote(model) + " " + kSingle + " --to up-up"), "--to");
  refused(ipend_cli("swingup " + quote(model) + " " + kSingle + " --threads -1"),
          "--threads: must be >= 0 (0: every hardware thread), got -1");
  refused(ipend_cli("swingup " + quote(model) + " " + kSingle + " -o " + quote(model)),
          "refusing to overwrite");

  // A plan for another model, a NaN in a plan, a missing plan.
  REQUIRE(ipend_cli("swingup " + quote(model) + " " + kSingle + " -q -o " + quote(plan)).code == 0);
  refused(ipend_cli("simulate " + quote(model_path("double.json")) + " --u-max 8.6 --controller " +
                    quote(plan)),
          "expected 14 columns");
  {
    std::string text = slurp(plan);
    const std::size_t second = text.find('\n', text.find('\n') + 1);
    const std::size_t comma = text.find(',', second + 1);
    text.replace(comma + 1, text.find(',', comma + 1) - comma - 1, "nan");
    std::ofstream(plan) << text;
  }
  refused(ipend_cli("simulate " + quote(model) + " --u-max 8.6 --controller " + quote(plan)),
          ":3: x: 'nan' is not a finite number");
  refused(ipend_cli("simulate " + quote(model) + " --u-max 8.6 --controller /nonexistent/plan.csv"),
          "cannot open");
  refused(ipend_cli("simulate " + quote(model) + " --controller " + quote(plan) +
                    " --u-max 8.6 -o " + quote(plan)),
          "refusing to overwrite");
  refused(ipend_cli("simulate " + quote(model) + " --controller " + quote(plan) + " --pulse 1,0,1"),
          "cannot be combined");
  refused(ipend_cli("simulate " + quote(model) + " --lqr --u-table " + quote(plan) + " --t-end 1"),
          "exclude each other");
  refused(ipend_cli("simulate " + quote(model) + " --lqr --t-end 1 --sample-time 0"),
          "--sample-time: must be > 0");
  refused(ipend_cli("simulate " + quote(model) + " --lqr"), "--t-end is required");
  refused(ipend_cli("simulate " + quote(model) + " --controller " + quote(plan)),
          "--controller needs --u-max");
  refused(ipend_cli("simulate " + quote(model) + " --t-end 1 --u-max 5"),
          "give it with --controller or --lqr");
  refused(ipend_cli("simulate " + quote(model) + " --t-end 1 --q-diag 1,1,1,1"),
          "--q-diag sets up the LQR");
  refused(ipend_cli("simulate " + quote(model) + " --lqr --t-end 1 --dt 0.003"),
          "--dt: must divide the controller's sample time 0.01");
  refused(
      ipend_cli("simulate " + quote(model_path("triple_ilmenau.json")) + " --t-end 1 --u-table " +
                quote(std::string(IPEND_SOURCE_DIR) + "/tests/data/force_table.csv")),
      "this model's input is the cart acceleration");
  {
    // A recorded force (CRLF lines) replays on a force-input model.
    const std::string run = temp_path("table_run.csv");
    const Result ok = ipend_cli(
        "simulate " + quote(model) + " --t-end 1 -q --u-table " +
        quote(std::string(IPEND_SOURCE_DIR) + "/tests/data/force_table.csv") + " -o " + quote(run));
    INFO("stderr: " << ok.err);
    REQUIRE(ok.code == 0);
    const CsvTable c = read_csv_table(slurp(run));
    const std::size_t f = c.column("force");
    CHECK(c.rows[10][static_cast<std::size_t>(f)] == 1.0);   // t = 0.1
    CHECK(c.rows[60][static_cast<std::size_t>(f)] == -1.0);  // t = 0.6
    std::filesystem::remove(run);
  }
  std::filesystem::remove(plan);
}

#endif

}  // namespace ipend_test_cli_swingup
