// SPDX-License-Identifier: MIT
// `ipend export-mjcf`: the MuJoCo model (MJCF) of a model file.
#include <fstream>
#include <iostream>
#include <ipend/json.hpp>
#include <ipend/mjcf.hpp>
#include <memory>
#include <string>

#include "commands.hpp"

namespace {

struct Options {
  std::string model, output, name = "ipend";
};

const ipend::cli::Registration reg{
    {"export-mjcf", "Write the MuJoCo model (MJCF XML) of a model file",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Writes the same cart and links as MuJoCo XML: a slide joint 'x' along the rail and "
           "hinges 'theta1'..'thetaN' about the plane normal (x-z plane, z up), each link and its "
           "weight as one body with the same mass, CoG and inertia, joint damping, gravity, and a "
           "motor 'F' on the cart (ctrl = cart force). MuJoCo's qpos is (x, theta_1, ...) for "
           "relative angles; for absolute angles qpos[i] = theta_i - theta_(i-1) (i >= 2). "
           "Simplified models and absolute joint friction have no MJCF equivalent (exit 2). "
           "MuJoCo's XML reader accepts chains up to ~97 links (100 nesting levels).\n"
           "Example: ipend export-mjcf examples/models/double.json -o double.xml");
       app.add_option("model", o->model, "model file (JSON)")->required();
       app.add_option("-o,--output", o->output, "output file (default: standard output)");
       app.add_option("--name", o->name, "MuJoCo model name (default: ipend)");
       return [o]() {
         const std::string xml = ipend::to_mjcf(ipend::load_model(o->model), o->name);
         if (o->output.empty()) {
           std::cout << xml;
           return;
         }
         std::ofstream out(o->output, std::ios::binary);
         if (!out) throw ipend::cli::UsageError(o->output + ": cannot write");
         out << xml;
         if (!out) throw ipend::cli::UsageError(o->output + ": cannot write");
       };
     }}};

}  // namespace
