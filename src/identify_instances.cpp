// SPDX-License-Identifier: MIT
// The functions of ipend/estimation/identify.hpp that run the algorithms, compiled once for
// ipend's own programs (CLI, tests, Python module, benchmarks), which see only their declarations
// (IPEND_EXTERN_IDENTIFY, CMake target ipend_control_instances): 30–45 s of compile time per
// including file otherwise.
#define IPEND_IDENTIFY_INSTANCES
#include <ipend/estimation/identify.hpp>
