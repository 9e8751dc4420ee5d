// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/control/equilibria.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/control/equilibria.hpp"
