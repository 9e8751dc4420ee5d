// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/integration/batch.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/integration/batch.hpp"
