// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the headers are <ipend/core/spatial.hpp> (the spatial
/// algebra) and <ipend/core/trig.hpp> (the sin/cos kernels and SIMD lanes), docs/ARCHITECTURE.md.
#pragma once

#include "ipend/core/spatial.hpp"
#include "ipend/core/trig.hpp"
