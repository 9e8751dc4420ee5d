// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/derivatives.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/derivatives.hpp"
