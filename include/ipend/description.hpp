// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/model/description.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/model/description.hpp"
