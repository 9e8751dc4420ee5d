// SPDX-License-Identifier: MIT
// The double instantiations of ipend/control/trajectory_optimization.hpp (the swing-up's iLQR,
// plan and multi-start), compiled once for ipend's own programs, which declare them extern
// (IPEND_EXTERN_CONTROL, as control_instances.cpp's): the CLI's swingup, the Python module, the
// tests and the examples would each compile them otherwise. -O1 in the Debug (sanitizer) build,
// as identify_instances.cpp, so that the instrumented swing-ups do not run at -O0.
#include <ipend/control/trajectory_optimization.hpp>

namespace ipend {
IPEND_TRAJECTORY_INSTANCES(template)
}  // namespace ipend
