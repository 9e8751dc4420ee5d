// SPDX-License-Identifier: MIT
// Figure 6: the double pendulum with no weight, a sphere, a cylinder, a ring on link 2.
// Usage: fig6_weights [output-dir [models-dir]] (default: results, examples/models); writes one
// CSV per variant, fig6_<variant>.csv.
#include "paper_experiments.hpp"

int main(int argc, char** argv) {
  return ipend::paper::figure_main(argc, argv, ipend::paper::figure6);
}
