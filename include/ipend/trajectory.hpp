// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the headers are <ipend/control/trajectory_optimization.hpp> and <ipend/io/plan_csv.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/control/trajectory_optimization.hpp"
#include "ipend/io/plan_csv.hpp"
