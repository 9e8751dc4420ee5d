// SPDX-License-Identifier: MIT
// The gnuplot script that `ipend animate RUN.csv --model MODEL.json` runs (its default options: 25
// frames/s, real time, 640 × 360; the GIF to gnuplot's standard output), written to standard
// output from the library's ipend/io/animation.hpp alone. The main job (examples/run.sh) draws
// its GIF with it instead of compiling the whole command-line tool for one animation.
// Usage: animation_script RUN.csv MODEL.json > run.gp && gnuplot run.gp > run.gif
#include <exception>
#include <fstream>
#include <iostream>
#include <ipend/io/animation.hpp>
#include <ipend/io/json.hpp>
#include <string>

int main(int argc, char** argv) {
  try {
    if (argc != 3)
      throw ipend::InvalidArgument(std::string("usage: ") + argv[0] + " RUN.csv MODEL.json");
    const std::string run = argv[1];
    const ipend::Model<double> model(ipend::load_model(argv[2]));
    std::ifstream in(run, std::ios::binary);
    if (!in) throw ipend::InvalidArgument(run + ": cannot open");
    const ipend::Motion motion = ipend::read_motion(in, model.links(), run);
    std::cout << ipend::gnuplot_animation(model, motion, ipend::AnimationOptions{}, "");
    std::cout.flush();
    if (!std::cout) throw ipend::InvalidArgument("standard output: cannot write the script");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 2;
  }
}
