// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/crba.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/crba.hpp"
