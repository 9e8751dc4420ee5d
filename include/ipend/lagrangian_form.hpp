// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/lagrangian_form.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/lagrangian_form.hpp"
