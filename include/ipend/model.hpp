// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/model/model.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/model/model.hpp"
