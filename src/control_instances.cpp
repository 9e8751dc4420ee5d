// SPDX-License-Identifier: MIT
// The double instantiations of ipend/control/lqr.hpp, place.hpp and kalman.hpp, compiled once for
// ipend's own programs (CLI, tests, examples), which declare them extern (IPEND_EXTERN_CONTROL, CMake target
// ipend_control_instances): up to a minute of compile time per including file otherwise.
// linearize_instances.cpp holds those of ipend/control/linearize.hpp.
#include <ipend/control/kalman.hpp>
#include <ipend/control/lqr.hpp>
#include <ipend/control/place.hpp>

namespace ipend {
IPEND_CONTROL_INSTANCES(template)
IPEND_PLACE_INSTANCES(template)
IPEND_KALMAN_INSTANCES(template)
}  // namespace ipend
