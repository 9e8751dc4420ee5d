// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/model/kinematics.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/model/kinematics.hpp"
