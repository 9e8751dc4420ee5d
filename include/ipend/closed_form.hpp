// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/algorithm/closed_form.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/algorithm/closed_form.hpp"
