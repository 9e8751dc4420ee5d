// SPDX-License-Identifier: MIT
// Figure 7: the single pendulum seen from the references top, left, bottom, right (cw).
// Usage: fig7_references [output-dir [models-dir]] (default: results, examples/models); writes one
// CSV per variant, fig7_<variant>.csv.
#include "paper_experiments.hpp"

int main(int argc, char** argv) {
  return ipend::paper::figure_main(argc, argv, ipend::paper::figure7);
}
