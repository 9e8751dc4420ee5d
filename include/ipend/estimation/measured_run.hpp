// SPDX-License-Identifier: MIT
#pragma once

/// The data of one measured run (a rig's log), as identification uses it; io/run_csv.hpp reads it
/// from a CSV. (integration/simulate.hpp's RecordedRun is the simulator's own record.)

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ipend {

/// One measured run: strictly increasing times t [s] and one row per sample of the positions
/// q = (x, θ_1 … θ_n) (angles unwrapped), of the rates (no columns: not recorded, estimated)
/// and of the input u (force input: the cart force [N]; acceleration input: ẍ [m/s²], or empty
/// to estimate ẍ from x).
struct MeasuredRun {
  std::string name;
  std::vector<double> t;
  Eigen::MatrixXd q, v;
  Eigen::VectorXd u;
  std::string input_column;  ///< the file's column u came from (force or u), if read from a file
};

/// Undoes encoder wraps in the angle columns of q (all but the first): a jump of more than π
/// between two samples is taken as a wrap, θ_k += 2π round((θ_{k−1} − θ_k) / 2π) cumulatively.
inline void unwrap_angles(Eigen::MatrixXd& q) {
  const double two_pi = 6.283185307179586476925;
  for (Eigen::Index c = 1; c < q.cols(); ++c) {
    double offset = 0.0, previous = q.rows() > 0 ? q(0, c) : 0.0;
    for (Eigen::Index k = 1; k < q.rows(); ++k) {
      const double raw = q(k, c);
      offset -= two_pi * std::round((raw - previous) / two_pi);
      previous = raw;
      q(k, c) = raw + offset;
    }
  }
}

}  // namespace ipend
