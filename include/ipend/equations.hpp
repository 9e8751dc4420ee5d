// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/io/equations.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/io/equations.hpp"
