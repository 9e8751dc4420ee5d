// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/integration/step.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/integration/step.hpp"
