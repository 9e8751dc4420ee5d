// SPDX-License-Identifier: MIT
#pragma once

/// Run-time-size Eigen matrix and vector aliases of the control layer (linearize.hpp, lqr.hpp,
/// equilibria.hpp), here so that a header needing only the names does not include the dynamics.

#include <Eigen/Core>

namespace ipend {

/// An Eigen::Matrix<Scalar, Dynamic, Dynamic>.
template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
/// An Eigen::Matrix<Scalar, Dynamic, 1>.
template <typename Scalar>
using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

}  // namespace ipend
