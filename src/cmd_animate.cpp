// SPDX-License-Identifier: MIT
// `ipend animate RUN.csv --model MODEL.json -o run.gif`: an animated GIF of a recorded run, drawn
// by gnuplot's `gif animate` terminal from the script ipend/io/animation.hpp writes.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ipend/io/animation.hpp>
#include <ipend/io/json.hpp>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"
#include "gnuplot.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_animate {
namespace {

using namespace ipend::cli::gnuplot;

struct Options {
  std::string run, model, output;
  ipend::AnimationOptions animation;
};

void run(const Options& o) {
  try {
    ipend::frame_delay(o.animation);
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::UsageError(std::string("--") + e.what());  // "fps: …" → "--fps: …"
  }
  ipend::cli::check_output("-o", o.output, {o.model, o.run});
  check_image_name("-o", o.output, "animate", "GIF");
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  ipend::cli::TextStream in(ipend::cli::read_text(o.run, ipend::cli::FileKind::csv));
  const ipend::Motion motion = ipend::read_motion(in, model.links(), o.run);

  // The script writes the GIF to gnuplot's standard output: no file name reaches gnuplot.
  render(ipend::gnuplot_animation(model, motion, o.animation, ""), o.output, "ipend_animate_",
         "GIF89a",
         "gnuplot wrote no GIF (does it have the gif terminal? `echo 'set terminal' | gnuplot`)");
}

const ipend::cli::Registration reg{
    {"animate", "Draw a run CSV (ipend simulate's) as an animated GIF with gnuplot",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Reads t,x,theta1..thetaN (the first columns of the CSV; further columns are ignored), "
           "resamples them by linear interpolation at --fps and draws each frame to scale: the "
           "cart on its track, the links, the weights, the time. Plays at --speed times real "
           "time (the frame delay is 100/fps hundredths of a second, rounded). Needs gnuplot "
           "with its gif terminal (docs/SIMULATION.md).\n"
           "Example: ipend simulate examples/models/double.json --t-end 5 --pulse 0.2,0,0.1 -q "
           "-o run.csv && ipend animate run.csv --model examples/models/double.json -o run.gif");
       app.add_option("run", o->run, "run CSV (header t,x,theta1..thetaN,...)")->required();
       app.add_option("--model", o->model, "model file (JSON) the run is of")->required();
       app.add_option("-o,--output", o->output,
                      "GIF file to write (a .png, .jpg, ... name is refused)")->required();
       ipend::cli::real(
           app.add_option("--fps", o->animation.fps, "frames per second, 0.01 to 50 (default 25)"));
       ipend::cli::whole(
           app.add_option("--width", o->animation.width, "width [pixels] (default 640)"));
       ipend::cli::whole(
           app.add_option("--height", o->animation.height, "height [pixels] (default 360)"));
       ipend::cli::real(
           app.add_option("--speed", o->animation.speed,
                          "run seconds per second of playback (default 1: real time)"));
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_animate
