// SPDX-License-Identifier: MIT
// `ipend equations`: the motion equations of a model file as text, LaTeX, Octave, C or Python.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <ipend/io/equations.hpp>
#include <ipend/io/json.hpp>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_equations {
namespace {

struct Options {
  std::string model, output, format = "text", name = "ipend_dynamics";
  bool symbolic = false, standalone = false;
};

const ipend::cli::Registration reg{
    {"equations", "Print the motion equations as text, LaTeX, MATLAB/Octave, C or Python",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Writes one Euler-Lagrange equation per coordinate q = (x, theta_1..theta_n) and the "
           "matrix form M(q) qdd + h(q, qdot) = Q with every entry (text, latex), or code that "
           "computes (M, h, qdd) at (q, qdot, u): an Octave/MATLAB function file, a C99 header, "
           "a Python module (standard library only). Numbers are the model's, printed to round "
           "trip; --symbolic writes the parameters as symbols (docs/EQUATIONS.md).\n"
           "Example: ipend equations examples/models/double.json --format latex --standalone "
           "-o double.tex");
       app.add_option("model", o->model, "model file (JSON)")->required();
       app.add_option("--format", o->format, "text, latex, octave, c or python (default: text)");
       app.add_flag("--symbolic", o->symbolic, "parameters as symbols, lumped constants defined");
       app.add_option("--name", o->name, "function name of the code (default: ipend_dynamics)");
       app.add_flag("--standalone", o->standalone, "latex: a complete document");
       app.add_option("-o,--output", o->output, "output file (default: standard output)");
       return [o]() {
         ipend::EquationOptions opt;
         opt.format = ipend::parse_equation_format(o->format, "--format");
         opt.symbolic = o->symbolic;
         opt.standalone = o->standalone;
         opt.name = o->name;
         if (!o->output.empty()) ipend::cli::check_output("-o", o->output, {o->model});
         const ipend::Model<double> model(ipend::cli::read_model(o->model));
         std::string text;
         try {
           text = ipend::equations(model, opt);
         } catch (const ipend::InvalidArgument& e) {
           throw ipend::cli::option_error(e, {{"name", "--name"}, {"standalone", "--standalone"}});
         }
         if (o->output.empty())
           std::cout << text;
         else
           ipend::cli::write_file_atomically("-o", o->output, {o->model},
                                             [&](std::ostream& out) { out << text; });
       };
     }}};

}  // namespace
}  // namespace ipend_cmd_equations
