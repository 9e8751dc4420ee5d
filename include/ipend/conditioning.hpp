// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/conditioning.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/conditioning.hpp"
