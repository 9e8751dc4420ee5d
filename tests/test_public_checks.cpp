// SPDX-License-Identifier: MIT
// The public checks the CLI and the Python package call before they run anything: each throws the
// message of the function it guards (shown, json_fields, check_simulation_options,
// check_step_arguments, check_plot_options).
#include <doctest/doctest.h>

#include <functional>
#include <ipend/integration/simulate.hpp>
#include <ipend/integration/step.hpp>
#include <ipend/io/json.hpp>
#include <ipend/io/plot.hpp>
#include <limits>
#include <string>

#include "support.hpp"

namespace {

/// The InvalidArgument message `f` throws, or "" if it returns.
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ipend::InvalidArgument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("public checks: shown escapes control and non-ASCII bytes and cuts at 64 characters") {
  CHECK(ipend::shown("sim\nulate") == "sim\\x0aulate");
  CHECK(ipend::shown("caf\xc3\xa9") == "caf\\xc3\\xa9");
  CHECK(ipend::shown(std::string(70, 'a')) == std::string(64, 'a') + "...");
}

TEST_CASE("public checks: json_fields name the field as the model files do") {
  namespace jf = ipend::json_fields;
  const nlohmann::json j = ipend::parse_json(R"({"q": [1, true], "x": 2})");
  CHECK(jf::number(jf::required(j, "states[0]", "x"), "states[0].x") == 2.0);
  CHECK(jf::find(j, "v") == nullptr);
  CHECK(message_of([&] { jf::required(j, "states[0]", "v"); }) ==
        "states[0].v: missing required field");
  CHECK(message_of([&] { jf::only(j, "states[0]", {"q"}); }) == "states[0].x: unknown field");
  CHECK(message_of([&] { jf::number(j["q"][1], "states[0].q[1]"); }) ==
        "states[0].q[1]: expected a number, got boolean");
  CHECK(message_of([&] { jf::object(j["q"], "states[0].q"); }) ==
        "states[0].q: expected an object, got array");
  CHECK(jf::printable("a\tb") == "a\\u0009b");
}

TEST_CASE("public checks: check_simulation_options refuses what simulate refuses") {
  const ipend::Model<double> model(ipend::test::bogdanov());
  ipend::SimulationOptions o;
  o.t_end = -1.0;
  const std::string expected = "t_end: must be > t0 (0), got -1";
  CHECK(message_of([&] { ipend::check_simulation_options(o); }) == expected);
  CHECK(message_of([&] {
          ipend::simulate(model, Eigen::VectorXd::Zero(2 * model.nv()), ipend::InputSignal::zero(),
                          o, [](const ipend::Sample&) {});
        }) == expected);
  o.t_end = 1.0;
  CHECK(message_of([&] { ipend::check_simulation_options(o); }).empty());
}

TEST_CASE("public checks: check_step_arguments refuses what rk4_step refuses") {
  const ipend::Model<double> model(ipend::test::bogdanov());
  ipend::StepData<double> sd(model);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
  CHECK(message_of([&] { ipend::check_step_arguments(model, z, 0.0, 0.01); }).empty());
  z(3) = std::numeric_limits<double>::quiet_NaN();
  const std::string expected = "z[3]: must be finite, got nan";
  CHECK(message_of([&] { ipend::check_step_arguments(model, z, 0.0, 0.01); }) == expected);
  CHECK(message_of([&] { ipend::rk4_step(model, sd, z, 0.0, 0.01); }) == expected);
  z(3) = 0.0;
  CHECK(message_of([&] { ipend::check_step_arguments(model, z, 0.0, -1.0); }) ==
        "dt: must be > 0 and finite, got -1");
}

TEST_CASE("public checks: check_plot_options refuses an image size outside 64 to 4096 pixels") {
  ipend::PlotOptions o;
  CHECK(message_of([&] { ipend::check_plot_options(o); }).empty());
  o.height = 20;
  CHECK(message_of([&] { ipend::check_plot_options(o); }) ==
        "height: must be in [64, 4096] pixels, got 20");
}
