// SPDX-License-Identifier: MIT
// `ipend export-mjcf`: the MuJoCo model (MJCF) of a model file.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <ipend/io/json.hpp>
#include <ipend/io/mjcf.hpp>
#include <memory>
#include <string>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_export_mjcf {
namespace {

struct Options {
  std::string model, output, name = "ipend";
};

/// Links up to which MuJoCo reads the export: its XML reader (tinyxml2) refuses elements nested
/// deeper than 100 levels; MuJoCo 2.2.2 with tinyxml2 9 reads 95 links and refuses 96
/// (XML_ELEMENT_DEPTH_EXCEEDED), as tests/test_cli_vocabulary.cpp checks with MuJoCo.
constexpr std::size_t mujoco_max_links = 95;

void run(const Options& o) {
  const ipend::Description d = ipend::cli::read_model(o.model);
  if (!o.output.empty()) ipend::cli::check_output("-o", o.output, {o.model});
  std::string xml;
  try {
    xml = ipend::to_mjcf(d, o.name);
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::UsageError(ipend::cli::input_name(o.model) + ": " + e.what());
  }
  if (d.links.size() > mujoco_max_links)
    std::fprintf(stderr,
                 "ipend export-mjcf: warning: %zu links nest deeper than MuJoCo's XML reader "
                 "accepts (at most %zu links: 100 levels of elements); MuJoCo will refuse this "
                 "file\n",
                 d.links.size(), mujoco_max_links);
  if (d.input == ipend::Input::acceleration)
    std::fprintf(stderr,
                 "ipend export-mjcf: warning: the model's input is the cart acceleration; MuJoCo "
                 "has no acceleration input, so the export has a force motor F (ctrl = cart "
                 "force)\n");
  if (o.output.empty()) {
    std::cout << xml;
    return;
  }
  ipend::cli::write_file_atomically("-o", o.output, {o.model},
                                    [&](std::ostream& out) { out << xml; });
}

const ipend::cli::Registration reg{
    {"export-mjcf", "Write the MuJoCo model (MJCF XML) of a model file", [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Writes the same cart and links as MuJoCo XML: a slide joint 'x' along the rail and "
           "hinges 'theta1'..'thetaN' about the plane normal (x-z plane, z up), each link and its "
           "weight as one body with the same mass, CoG and inertia, joint damping, gravity, and a "
           "motor 'F' on the cart (ctrl = cart force). MuJoCo's qpos is (x, theta_1, ...) for "
           "relative angles; for absolute angles qpos[i] = theta_i - theta_(i-1) (i >= 2). "
           "Simplified models, absolute joint friction and Coulomb friction have no MJCF "
           "equivalent (exit 2). "
           "MuJoCo's XML reader accepts chains up to 95 links (100 nesting levels); deeper "
           "chains and acceleration-input models are exported with a warning.\n"
           "Example: ipend export-mjcf examples/models/double.json -o double.xml");
       app.add_option("model", o->model, "model file (JSON; - for standard input)")->required();
       app.add_option("-o,--output", o->output, "output file (default: standard output)");
       app.add_option("--name", o->name, "MuJoCo model name (default: ipend)");
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_export_mjcf
