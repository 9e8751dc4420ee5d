// SPDX-License-Identifier: MIT
#pragma once
// Running Octave's control package from a test (test_place.cpp, test_kalman.cpp): a matrix as
// Octave text with every digit, a shell command's exit status, and whether octave-cli has the
// package (Debian octave-control).
#include <sys/wait.h>

#include <cstdlib>
#include <sstream>
#include <string>

#include <Eigen/Core>

namespace ipend::test {

/// m as an Octave matrix literal, 17 significant digits: "[a b; c d]".
inline std::string octave_matrix(const Eigen::MatrixXd& m) {
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) s << (j ? " " : "") << m(i, j);
    s << (i + 1 < m.rows() ? "; " : "");
  }
  return s.str() + "]";
}

/// The exit status of a shell command (-1 if it did not exit).
inline int shell_status(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Whether octave-cli is installed and loads the control package.
inline bool have_octave_control() {
  return shell_status("command -v octave-cli >/dev/null 2>&1") == 0 &&
         shell_status("octave-cli --no-window-system --quiet --eval 'pkg load control' >/dev/null 2>&1") == 0;
}

}  // namespace ipend::test
