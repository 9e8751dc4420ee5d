// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/io/animation.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/io/animation.hpp"
