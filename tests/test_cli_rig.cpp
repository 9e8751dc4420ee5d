// SPDX-License-Identifier: MIT
// `ipend simulate` on a rig (--measure, --sensor-noise, --quantize, --seed, --estimator, --delay)
// as a separate process: LQG balances with quantized noisy encoders and a sample of delay, each
// input is the LQR gain of `ipend lqr` applied to the previous sample's estimate, exact
// full-state sensing changes nothing, the EKF replays a swing-up plan from encoders, and bad
// input is one line with exit code 2.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli rig: not built") { ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test"); }

#else

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/io/csv.hpp>
#include <ipend/control/equilibria.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ipend_test_cli_rig {

using namespace ipend;
using namespace ipend::test;

namespace {

std::string model_path(const char* name) { return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name; }

const char* kLqr = " --lqr --at upright --q-diag 10,100,1,1 --r 0.1 --sample-time 0.01 --q0 0,0.1 ";
const char* kRig = " --measure x,theta1 --sensor-noise 2e-5,5e-4 --quantize 50000,4096 --seed 3 ";

}  // namespace

TEST_CASE("cli rig: LQG balances from quantized noisy encoders with a sample of delay - u is the LQR gain on the last estimate") {
  const std::string model = model_path("single.json"), run = temp_path("rig.csv");
  const Result r = ipend_cli("simulate " + quote(model) + kLqr + kRig +
                             "--estimator kalman --process-noise 1e-10,1e-10,1e-6,1e-4 --delay 1 --t-end 6 -q -o " +
                             quote(run));
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const CsvTable c = read_csv_table(slurp(run));
  CHECK(c.header == std::vector<std::string>{"t", "x", "theta1", "x_dot", "theta1_dot", "force", "kinetic",
                                             "potential", "y_x", "y_theta1", "x_hat", "theta1_hat",
                                             "x_dot_hat", "theta1_dot_hat"});
  REQUIRE(c.rows.size() == 601);
  // The LQR gain from the lqr command, for the same design.
  const Result lqr = ipend_cli("lqr " + quote(model) + " --at upright --q-diag 10,100,1,1 --r 0.1 --sample-time 0.01");
  REQUIRE(lqr.code == 0);
  const nlohmann::json j = nlohmann::json::parse(lqr.out);
  std::vector<double> K;
  for (const auto& k : j["K"][0]) K.push_back(k.get<double>());
  const std::size_t f = c.column("force"), hat = c.column("x_hat"), yx = c.column("y_x"), yt = c.column("y_theta1");
  const double dx = 1.0 / 50000, dth = 2 * EIGEN_PI / 4096;
  double worst_u = 0.0, worst_theta = 0.0;
  CHECK(c.rows[0][f] == 0.0);  // nothing computed before the first sample arrives
  for (std::size_t k = 0; k + 1 < c.rows.size(); ++k) {
    const std::vector<double>& row = c.rows[k];
    CHECK(std::abs(row[yx] / dx - std::round(row[yx] / dx)) < 1e-6);
    CHECK(std::abs(row[yt] / dth - std::round(row[yt] / dth)) < 1e-6);
    if (k >= 1) {
      double u = 0.0;
      for (std::size_t i = 0; i < 4; ++i) u -= K[i] * c.rows[k - 1][hat + i];
      worst_u = std::max(worst_u, std::abs(u - row[f]) / std::max(1.0, std::abs(u)));
    }
    if (k >= 100) worst_theta = std::max(worst_theta, std::abs(row[hat + 1] - row[2]));
  }
  MESSAGE("u against -K z_hat of the sample before: " << worst_u << "; worst |theta_hat - theta| after 1 s "
                                                      << worst_theta);
  CHECK(worst_u < 1e-12);
  CHECK(worst_theta < 3e-3);
  const std::vector<double>& end = c.rows.back();
  CHECK(std::abs(end[1]) < 0.01);
  CHECK(std::abs(end[2]) < 0.005);
  std::filesystem::remove(run);
}

TEST_CASE("cli rig: every state measured exactly with no delay is the plain closed loop") {
  const std::string model = model_path("single.json"), plain = temp_path("plain.csv"), rig = temp_path("exact.csv");
  REQUIRE(ipend_cli("simulate " + quote(model) + kLqr + "--t-end 2 -q -o " + quote(plain)).code == 0);
  REQUIRE(ipend_cli("simulate " + quote(model) + kLqr + "--t-end 2 --measure theta1_dot,x,theta1,x_dot -q -o " +
                    quote(rig))
              .code == 0);
  const CsvTable a = read_csv_table(slurp(plain)), b = read_csv_table(slurp(rig));
  REQUIRE(a.rows.size() == b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k)
    for (std::size_t i = 0; i < a.header.size(); ++i) CHECK(a.rows[k][i] == b.rows[k][i]);
  std::filesystem::remove(plain);
  std::filesystem::remove(rig);
}

TEST_CASE("cli rig: the EKF replays a swing-up plan from x and theta encoders with a sample of delay") {
  const std::string model = model_path("quanser_ip02.json"), plan = temp_path("rig-plan.csv"),
                    run = temp_path("rig-swing.csv");
  REQUIRE(ipend_cli("swingup " + quote(model) + " --t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35 -q -o " +
                    quote(plan))
              .code == 0);
  const Result r = ipend_cli("simulate " + quote(model) + " --controller " + quote(plan) +
                             " --u-max 8.6 --measure x,theta1 --quantize 50000,4096 --delay 1 --estimator ekf "
                             "--process-noise 1e-10,1e-10,1e-5,1e-3 -q -o " +
                             quote(run));
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const CsvTable c = read_csv_table(slurp(run));
  const std::size_t th = c.column("theta1"), hat = c.column("theta1_hat"), rate = c.column("theta1_dot"),
                    rate_hat = c.column("theta1_dot_hat");
  double worst_angle = 0.0, worst_rate = 0.0;
  for (std::size_t k = 10; k < c.rows.size(); ++k) {
    worst_angle = std::max(worst_angle, std::abs(c.rows[k][hat] - c.rows[k][th]));
    worst_rate = std::max(worst_rate, std::abs(c.rows[k][rate_hat] - c.rows[k][rate]));
  }
  const std::vector<double>& end = c.rows.back();
  MESSAGE("EKF: worst |theta_hat - theta| " << worst_angle << " rad, worst rate error " << worst_rate
                                            << " rad/s; final theta " << wrap_angle(end[th]));
  CHECK(worst_angle < 3 * 2 * EIGEN_PI / 4096);
  CHECK(std::abs(wrap_angle(end[th])) < 0.02);
  CHECK(std::abs(end[rate]) < 0.1);
  std::filesystem::remove(plan);
  std::filesystem::remove(run);
}

namespace {

/// Runs the exported controller `header` (compiled by gcc -std=c99 -Wall -Wextra -Werror
/// -pedantic) on the y columns of every controller sample of `run` and returns the largest
/// |u_C − force| / max(1, |force|) against the run's applied inputs.
double exported_controller_error(const std::string& header, const CsvTable& run, std::size_t samples) {
  std::vector<std::size_t> y;
  for (std::size_t i = 0; i < run.header.size(); ++i)
    if (run.header[i].rfind("y_", 0) == 0) y.push_back(i);
  const std::string data = temp_path("ctrl-data.txt"), driver = temp_path("ctrl-driver.c"),
                    exe = temp_path("ctrl-driver");
  {
    std::ofstream out(data);
    out << samples << " " << y.size() << "\n";
    for (std::size_t k = 0; k < samples; ++k) {
      for (std::size_t i : y) out << format_number(run.rows[k][i]) << " ";
      out << format_number(run.rows[k][run.column("force")]) << "\n";
    }
  }
  std::ofstream(driver) << "#include <stdio.h>\n#include <math.h>\n#include \"" << header << "\"\n"
                        << "int main(int argc, char **argv) {\n"
                           "  long rows, k; int m, i; double y[IPEND_CONTROLLER_NY], expected, u, err, worst = 0.0;\n"
                           "  ipend_controller_state s;\n"
                           "  FILE *f = argc > 1 ? fopen(argv[1], \"r\") : NULL;\n"
                           "  if (!f || fscanf(f, \"%ld %d\", &rows, &m) != 2 || m != IPEND_CONTROLLER_NY) return 3;\n"
                           "  ipend_controller_init(&s);\n"
                           "  for (k = 0; k < rows; ++k) {\n"
                           "    for (i = 0; i < m; ++i) if (fscanf(f, \"%lf\", &y[i]) != 1) return 4;\n"
                           "    if (fscanf(f, \"%lf\", &expected) != 1) return 5;\n"
                           "    ipend_controller_step(&s, y, &u);\n"
                           "    err = fabs(u - expected) / (fabs(expected) > 1.0 ? fabs(expected) : 1.0);\n"
                           "    if (err > worst) worst = err;\n"
                           "  }\n"
                           "  fclose(f);\n"
                           "  printf(\"%.17g\\n\", worst);\n"
                           "  return 0;\n"
                           "}\n";
  REQUIRE(std::system(("gcc -std=c99 -Wall -Wextra -Werror -pedantic " + quote(driver) + " -lm -o " + quote(exe))
                          .c_str()) == 0);
  const std::string out = temp_path("ctrl-out.txt");
  REQUIRE(std::system((quote(exe) + " " + quote(data) + " > " + quote(out)).c_str()) == 0);
  const double worst = std::stod(slurp(out));
  for (const std::string& f : {data, driver, exe, out}) std::filesystem::remove(f);
  return worst;
}

}  // namespace

TEST_CASE("cli rig: the exported C controller gives simulate's inputs from the same measurements to 1e-12 - LQG - a plan - the EKF") {
  const std::string model = quote(model_path("single.json")), run = temp_path("c-run.csv"), header = temp_path("ctrl.h");
  // theta1 first: y's order is --measure's, not z's.
  const std::string options = std::string(kLqr) +
                              " --measure theta1,x --sensor-noise 5e-4,2e-5 --quantize 50000,4096 --seed 3 "
                              "--estimator kalman --process-noise 1e-10,1e-10,1e-6,1e-4 --delay 2 --u-max 3 ";
  REQUIRE(ipend_cli("simulate " + model + options + "--t-end 6 -q -o " + quote(run)).code == 0);
  const std::string exported = " --lqr --at upright --q-diag 10,100,1,1 --r 0.1 --sample-time 0.01 --measure "
                               "theta1,x --sensor-noise 5e-4,2e-5 --quantize 50000,4096 --estimator kalman "
                               "--process-noise 1e-10,1e-10,1e-6,1e-4 --delay 2 --u-max 3 -o ";
  const Result e = ipend_cli("export-controller " + model + exported + quote(header));
  INFO("stderr: " << e.err);
  REQUIRE(e.code == 0);
  const CsvTable t = read_csv_table(slurp(run));
  double peak = 0.0;
  for (const std::vector<double>& row : t.rows) peak = std::max(peak, std::abs(row[t.column("force")]));
  CHECK(peak == 3.0);  // the bound acted
  const double lqg = exported_controller_error(header, t, t.rows.size() - 1);
  MESSAGE("LQG with delay 2 and saturation: C against simulate " << lqg);
  CHECK(lqg <= 1e-12);

  // A swing-up plan, every state measured through the encoders' counts, no filter, from theta =
  // -pi (the plan starts at +pi: every angle error is wrapped, in C as in the library).
  const std::string plan = temp_path("c-plan.csv"), quanser = quote(model_path("quanser_ip02.json"));
  REQUIRE(ipend_cli("swingup " + quanser + " --t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35 -q -o " +
                    quote(plan))
              .code == 0);
  const std::string rig = " --controller " + quote(plan) +
                          " --u-max 8.6 --measure x,theta1,x_dot,theta1_dot --delay 1 ";
  REQUIRE(ipend_cli("simulate " + quanser + rig + "--quantize 50000,4096 --q0 0,-3.141592653589793 -q -o " +
                    quote(run))
              .code == 0);
  REQUIRE(ipend_cli("export-controller " + quanser + rig + "-o " + quote(header)).code == 0);
  const CsvTable p = read_csv_table(slurp(run));
  const double swing = exported_controller_error(header, p, p.rows.size() - 1);
  MESSAGE("swing-up plan with delay 1: C against simulate " << swing);
  CHECK(swing <= 1e-12);
  CHECK(std::abs(wrap_angle(p.rows.back()[p.column("theta1")])) < 0.02);

  // The same plan from x and theta1 alone, rates from the EKF (the model's dynamics, an RK4 step
  // and complex-step Jacobians in C).
  const std::string ekf = " --controller " + quote(plan) +
                          " --u-max 8.6 --measure theta1,x --quantize 50000,4096 --delay 1 --estimator ekf "
                          "--process-noise 1e-10,1e-10,1e-5,1e-3 ";
  REQUIRE(ipend_cli("simulate " + quanser + ekf + "-q -o " + quote(run)).code == 0);
  const Result x = ipend_cli("export-controller " + quanser + ekf + "--name ipend_controller -o " + quote(header));
  INFO("stderr: " << x.err);
  REQUIRE(x.code == 0);
  const CsvTable q = read_csv_table(slurp(run));
  const double through_ekf = exported_controller_error(header, q, q.rows.size() - 1);
  MESSAGE("swing-up plan through the EKF, delay 1: C against simulate " << through_ekf);
  CHECK(through_ekf <= 1e-12);
  CHECK(std::abs(wrap_angle(q.rows.back()[q.column("theta1")])) < 0.02);
  for (const std::string& f : {run, header, plan}) std::filesystem::remove(f);
}

TEST_CASE("cli rig: export-controller refuses what it cannot export with one line") {
  const std::string model = quote(model_path("single.json")), header = temp_path("refused.h");
  const auto refused = [&](const std::string& args, const std::string& expected) {
    check_one_line_error(ipend_cli("export-controller " + model + " " + args + " -o " + quote(header)), expected);
    CHECK_FALSE(std::filesystem::exists(header));
  };
  refused("--measure x,theta1", "give one controller to export");
  refused("--lqr --measure x,theta1 --seed 4", "--seed draws the simulated sensor noise");
  refused("--lqr --measure x,theta1", "--measure: x_dot is not measured");
  refused("--lqr --name 9lives", "--name: must be a C identifier");
  refused("--lqr --measure x,theta1,x_dot,theta1_dot --quantize 5e4,4096", "--quantize only sets the filter's default measurement variances");
  refused("--lqr --u-table " + model, "--u-table is an open-loop input");
}

TEST_CASE("cli rig: bad rig options are one line and exit code 2") {
  const std::string model = quote(model_path("single.json"));
  const auto refused = [](const Result& r, const std::string& expected) { check_one_line_error(r, expected); };
  const std::string lqr = "simulate " + model + kLqr + "--t-end 1 ";
  refused(ipend_cli(lqr + "--estimator kalman --process-noise 0,0,1,1"), "--estimator needs --measure");
  refused(ipend_cli(lqr + "--measure x,theta2"), "--measure: 'theta2' is not a state of this model");
  refused(ipend_cli(lqr + "--measure x,x"), "--measure: 'x' is named twice");
  refused(ipend_cli(lqr + "--measure x,theta1"), "--measure: x_dot is not measured: give --estimator");
  refused(ipend_cli(lqr + "--measure x,theta1 --sensor-noise 1e-3,-1 --estimator ekf --process-noise 0,0,1,1"),
          "--sensor-noise: entry 1 must be >= 0");
  refused(ipend_cli(lqr + "--measure x,theta1 --sensor-noise 1e-3"), "--sensor-noise: expected 2");
  refused(ipend_cli(lqr + "--measure x,theta1 --quantize 1,2,3"), "--quantize: expected 2");
  refused(ipend_cli(lqr + "--measure x,theta1 --estimator ukf --process-noise 0,0,1,1"),
          "--estimator: expected kalman or ekf, got 'ukf'");
  refused(ipend_cli(lqr + "--measure x,theta1 --estimator ekf"), "--estimator needs --process-noise");
  refused(ipend_cli(lqr + "--measure x,theta1 --estimator ekf --process-noise 0,0,-1,1 --sensor-noise 1,1"),
          "--process-noise: entry 2 must be >= 0");
  refused(ipend_cli(lqr + "--measure x,theta1 --estimator ekf --process-noise 0,0,1,1"),
          "--measurement-noise: needed, x has neither --sensor-noise nor --quantize");
  refused(ipend_cli(lqr + "--measure x,theta1 --estimator ekf --process-noise 0,0,1,1 --measurement-noise 1,0"),
          "--measurement-noise: entry 1 must be > 0");
  refused(ipend_cli(lqr + "--process-noise 0,0,1,1"), "--process-noise sets up the estimator");
  refused(ipend_cli(lqr + "--delay -1"), "--delay: must be in [0, 100000]");
  refused(ipend_cli(lqr + "--delay 1.5"), "--delay");
  refused(ipend_cli("simulate " + model + " --t-end 1 --measure x"), "--measure sets up the rig of a closed loop");
  refused(ipend_cli("simulate " + model + " --t-end 1 --seed 2"), "--seed sets up the rig of a closed loop");
  refused(ipend_cli(lqr + "--measure x,theta1,x_dot,theta1_dot --seed 2"), "--seed draws the sensor noise");
  refused(ipend_cli(lqr + "--delay 100001"), "--delay: must be in [0, 100000]");
  refused(ipend_cli(lqr + "--measure x,theta1,x_dot --quantize 5e4,4096 --estimator ekf --process-noise 0,0,1,1"),
          "--measurement-noise: needed, x_dot has no --sensor-noise (rates are not quantized");
  refused(ipend_cli(lqr + "--measure x,theta1 --sensor-noise 1e200,1 --estimator ekf --process-noise 0,0,1,1"),
          "--measurement-noise (or the sensor's own variance): R(0,0): must be finite");
}

}  // namespace ipend_test_cli_rig

#endif
