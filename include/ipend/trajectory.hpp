// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/control/trajectory_optimization.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/control/trajectory_optimization.hpp"
