// SPDX-License-Identifier: MIT
// `ipend plot RUN.csv -o run.png [--model MODEL.json]`: a PNG of a run CSV in panels, x(t)
// the angles θ_i(t) and the input, drawn by gnuplot from the script ipend/io/plot.hpp writes.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <ipend/io/plot.hpp>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"
#include "gnuplot.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_plot {
namespace {

using ipend::cli::UsageError;
using namespace ipend::cli::gnuplot;

struct Options {
  std::string run, model, output, title;
  ipend::PlotOptions plot;
};

void run(Options o) {
  try {
    ipend::check_plot_options(o.plot);
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--") + e.what());  // "width: …" → "--width: …"
  }
  ipend::cli::check_output("-o", o.output, {o.model, o.run});
  check_image_name("-o", o.output, "plot", "PNG");
  int links = -1;
  std::string frame;
  if (!o.model.empty()) {
    const ipend::Description d = ipend::cli::read_model(o.model);
    links = static_cast<int>(d.links.size());
    frame = std::string(ipend::to_string(d.frame.reference)) + "/" +
            ipend::to_string(d.frame.direction) + ", " + ipend::to_string(d.angles);
  }
  ipend::cli::TextStream in(ipend::cli::read_text(o.run, ipend::cli::FileKind::csv));
  const ipend::RunSeries series = ipend::read_run_series(in, o.run, links);
  const std::string name = std::filesystem::path(o.run).filename().string();
  o.plot.title = !o.title.empty() ? o.title
                 : o.model.empty()
                     ? name
                     : name + " (" + std::filesystem::path(o.model).filename().string() + ")";
  o.plot.angle_label = frame.empty() ? "angle [rad]" : "angle [rad] (" + frame + ")";

  // The script writes the PNG to gnuplot's standard output: no file name reaches gnuplot.
  render(ipend::gnuplot_run_plot(series, o.plot, ""), o.output, "ipend_plot_", "\x89PNG\r\n\x1a\n",
         "gnuplot wrote no PNG (does it have the pngcairo or png terminal? `echo 'set terminal' | "
         "gnuplot`)");
}

const ipend::cli::Registration reg{
    {"plot", "Plot a run CSV (ipend simulate's) as a PNG: x(t) above, the angles below",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Reads the columns t, x and theta1..thetaN of any CSV with that header (ipend "
           "simulate's, a swing-up plan; other columns are ignored) and draws panels over t: "
           "the cart position x, every angle and, when there is a force (or u) column, the "
           "input; one sample is refused. With --model the CSV must have that model's "
           "number of angles, and the angle axis names its frame. Needs gnuplot (pngcairo, else "
           "png terminal; docs/SIMULATION.md).\n"
           "Example: ipend simulate examples/models/double.json --t-end 10 --pulse 0.2,0,0.1 -q "
           "-o run.csv && ipend plot run.csv -o run.png\n");
       app.add_option("run", o->run, "run CSV (header with t, x, theta1..thetaN)")->required();
       app.add_option("-o,--output", o->output,
                      "PNG file to write (a .gif, .jpg, ... name is refused)")->required();
       app.add_option("--model", o->model, "model file (JSON) the run is of (optional)");
       ipend::cli::whole(app.add_option("--width", o->plot.width, "width [pixels] (default 1000)"));
       ipend::cli::whole(
           app.add_option("--height", o->plot.height, "height [pixels] (default 600)"));
       app.add_option("--title", o->title, "title (default: the CSV's file name)");
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_plot
