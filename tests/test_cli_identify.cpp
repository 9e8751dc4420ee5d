// SPDX-License-Identifier: MIT
// `ipend identify`: runs written by `ipend simulate` from a model with known friction, fitted from
// a start model with other friction values; the fitted file round-trips and holds the truth, the
// report names every field; bad input is exit code 2, one line on stderr and no file.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "support.hpp"

// Everything in a namespace named for the file: the CLI tests compile as unity TUs.
namespace ipend_test_cli_identify {

#ifndef IPEND_CLI

TEST_CASE("identify cli: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

namespace {

using ipend::test::check_one_line_error;
using ipend::test::listing;
using ipend::test::quote;
using ipend::test::Result;
using ipend::test::ScratchFolder;

void write(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

const char* truth_json = R"({
  "cart": {"mass": 1.5, "damping": 0.7, "coulomb": 0.4},
  "coulomb_velocity": 0.05,
  "links": [{"mass": 0.5, "length": 0.5, "damping": 0.02},
            {"mass": 0.75, "length": 0.75, "damping": 0.03}]
})";
const char* start_json = R"({
  "cart": {"mass": 1.5, "damping": 1.0, "coulomb": 0.2},
  "coulomb_velocity": 0.05,
  "links": [{"mass": 0.5, "length": 0.5, "damping": 0.01},
            {"mass": 0.75, "length": 0.75, "damping": 0.05}]
})";

}  // namespace

TEST_CASE("identify cli: simulated runs give back the friction of the model that made them") {
  const ScratchFolder dir("identify_friction");
  write(dir / "truth.json", truth_json);
  write(dir / "start.json", start_json);
  for (const char* run : {"a", "b", "c"}) {
    const std::string extra = std::string(run) == "a"   ? "--sine 4,0.3 --sine 2,1.1"
                              : std::string(run) == "b" ? "--sine 3,0.5 --sine 2,1.7 --q0 0,0.4,0"
                                                        : "--sine 5,0.2 --pulse 3,1,1.2";
    // Shorter under the sanitizers, whose CLI runs the fit at -O0 (about 50 times slower).
    const std::string span = IPEND_UNDER_ASAN ? " --t-end 6 --dt 0.004 " : " --t-end 8 --dt 0.002 ";
    const Result sim = ipend::test::ipend_cli("simulate " + quote((dir / "truth.json").string()) +
                                              span + extra + " -q -o " +
                                              quote((dir / (std::string(run) + ".csv")).string()));
    INFO("stderr: " << sim.err);
    REQUIRE(sim.code == 0);
  }
  const std::string fitted = (dir / "fitted.json").string(), report = (dir / "report.json").string(),
                    png = (dir / "fit.png").string();
  const Result r = ipend::test::ipend_cli(
      "identify " + quote((dir / "start.json").string()) + " " + quote((dir / "a.csv").string()) + " " +
      quote((dir / "b.csv").string()) + " --validate " + quote((dir / "c.csv").string()) +
      " --fit cart.damping,cart.coulomb,links.*.damping -o " + quote(fitted) + " --report " + quote(report) +
      " --plot " + quote(png));
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  // The fitted file is a model file: the start model with the fitted fields replaced.
  const ipend::Description d = ipend::load_model(fitted);
  CHECK(d.cart.mass == 1.5);
  CHECK(d.links[1].mass == 0.75);
  CHECK(ipend::test::close(d.cart.damping, 0.7, 0.0, 0.02));
  CHECK(ipend::test::close(d.cart.coulomb, 0.4, 0.0, 0.03));
  CHECK(ipend::test::close(d.links[0].damping, 0.02, 0.0, 0.05));
  CHECK(ipend::test::close(d.links[1].damping, 0.03, 0.0, 0.05));
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  REQUIRE(j["fields"].size() == 4);
  CHECK(j["fields"][0]["field"] == "cart.damping");
  CHECK(j["fields"][3]["field"] == "links.2.damping");
  CHECK(j["fields"][0]["start"] == 1.0);
  CHECK(j["fields"][0]["standard_error"].get<double>() > 0.0);
  CHECK(j["unidentifiable"].empty());
  CHECK(j["rates"]["estimated"] == false);  // simulate writes x_dot, theta1_dot, ...
  CHECK(j["base_parameters"]["values"].size() == 11);
  REQUIRE(j["validation_runs"].size() == 1);
  // The held-out run: the fitted model's segments stay within a millimetre and a milliradian.
  for (const char* c : {"x", "theta1", "theta2"}) CHECK(j["validation_runs"][0]["output_rms"][c].get<double>() < 1e-3);
  CHECK(ipend::test::slurp(png).compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0);
  CHECK(listing(dir.path()).size() == 8);  // 2 models, 3 runs, fitted, report, PNG: no scratch file
}

TEST_CASE("identify cli: bad input is one line on stderr - exit 2 - and no file") {
  const ScratchFolder dir("identify_bad");
  write(dir / "start.json", start_json);
  const std::string model = quote((dir / "start.json").string()), out = (dir / "out.json").string();
  write(dir / "run.csv", "t,x,theta1,theta2,force\n0,0,0,0,0\n0.01,0,0,0,1\n");
  write(dir / "nan.csv", "t,x,theta1,theta2,force\n0,0,0,0,0\n0.01,0,nan,0,1\n");
  write(dir / "back.csv", "t,x,theta1,theta2,force\n0,0,0,0,0\n0,0,0,0,1\n");
  write(dir / "noforce.csv", "t,x,theta1,theta2\n0,0,0,0\n");
  write(dir / "one.csv", "t,x,theta1,theta2,force\n0,0,0,0,0\n");
  write(dir / "three.csv", "t,x,theta1,theta2,theta3,force\n0,0,0,0,0,0\n");
  const auto run = [&](const std::string& csv, const std::string& fit) {
    return ipend::test::ipend_cli("identify " + model + " " + quote((dir / csv).string()) + " --fit " +
                                  quote(fit) + " -o " + quote(out));
  };
  check_one_line_error(run("nan.csv", "cart.damping"), "nan.csv:3: theta1:");
  check_one_line_error(run("back.csv", "cart.damping"), "back.csv:3: t: must be greater than the previous time 0");
  check_one_line_error(run("noforce.csv", "cart.damping"), "noforce.csv: no input column force (or u)");
  check_one_line_error(run("one.csv", "cart.damping"), "one.csv: has 1 sample");
  check_one_line_error(run("three.csv", "cart.damping"), "three.csv: expected 2 angle columns");
  check_one_line_error(run("run.csv", "cart.dampin"), "--fit: 'cart.dampin' is not a fittable field");
  check_one_line_error(run("run.csv", "links.*.weight.mass"), "--fit: 'links.*.weight.mass' is no field of any link");
  check_one_line_error(run("run.csv", "2.5"), "--fit: '2.5' is not a fittable field");
  check_one_line_error(run("missing.csv", "cart.damping"), "missing.csv: cannot open");
  check_one_line_error(ipend::test::ipend_cli("identify " + model + " " + quote((dir / "run.csv").string()) +
                                              " --fit cart.damping -o " + quote(out) + " --rate-window 0"),
                       "--rate-window: must be > 0 s");
  check_one_line_error(ipend::test::ipend_cli("identify " + model + " " + quote((dir / "run.csv").string()) +
                                              " --fit cart.damping -o " + model),
                       "is an input file");
  CHECK_FALSE(std::filesystem::exists(out));
}

#endif

}  // namespace ipend_test_cli_identify
