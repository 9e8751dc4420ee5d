// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/rnea.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/rnea.hpp"
