// SPDX-License-Identifier: MIT
// Figure 5 of the paper: the single pendulum, complete vs simplified model.
// Usage: fig5_models [output-dir [models-dir]] (default: results, examples/models); writes one
// CSV per variant, fig5_<variant>.csv.
#include "paper_experiments.hpp"

int main(int argc, char** argv) {
  return ipend::paper::figure_main(argc, argv, ipend::paper::figure5);
}
