// SPDX-License-Identifier: MIT
// Figure 8: the double pendulum with angles counted cw and ccw (top).
// Usage: fig8_directions [output-dir [models-dir]] (default: results, examples/models); writes one
// CSV per variant, fig8_<variant>.csv.
#include "paper_experiments.hpp"

int main(int argc, char** argv) {
  return ipend::paper::figure_main(argc, argv, ipend::paper::figure8);
}
