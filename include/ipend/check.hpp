// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/core/check.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/core/check.hpp"
