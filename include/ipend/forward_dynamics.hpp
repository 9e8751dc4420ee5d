// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/forward_dynamics.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/forward_dynamics.hpp"
