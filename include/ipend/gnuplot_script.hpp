// SPDX-License-Identifier: MIT
/// Deprecated path, kept for existing code: the header is <ipend/io/gnuplot_script.hpp> (docs/ARCHITECTURE.md).
#pragma once

#include "ipend/io/gnuplot_script.hpp"
