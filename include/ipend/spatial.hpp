// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/core/spatial.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/core/spatial.hpp"
