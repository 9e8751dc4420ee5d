// SPDX-License-Identifier: MIT
#pragma once

/// The text that ipend's gnuplot scripts (animation.hpp, plot.hpp) put around strings: quoting,
/// and the `set output` line. No user string can end a gnuplot command: control bytes are
/// dropped from labels and refused in file names.

#include <string>

#include "ipend/core/check.hpp"

namespace ipend::detail {

/// Text for a gnuplot single-quoted string: a quote is written twice, control bytes are dropped
/// (a newline would end the command and start another).
inline std::string gnuplot_quoted(const std::string& s) {
  std::string r = "'";
  for (const char c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) continue;
    r += c;
    if (c == '\'') r += '\'';
  }
  return r + "'";
}

/// The `set output` line for `path`: "set output\n" (gnuplot's standard output) for an empty
/// path, else the quoted name. Throws InvalidArgument naming `field` when the name holds a
/// control byte (it could not be written as given).
inline std::string gnuplot_set_output(const std::string& path, const char* field) {
  if (path.empty()) return "set output\n";
  for (const char c : path)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      fail(field, "the file name contains a control character; refusing it");
  return "set output " + gnuplot_quoted(path) + "\n";
}

}  // namespace ipend::detail
