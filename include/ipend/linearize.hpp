// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/control/linearize.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/control/linearize.hpp"
