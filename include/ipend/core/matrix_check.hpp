// SPDX-License-Identifier: MIT
#pragma once

/// The checks of matrix arguments (the linear designs of control/, the filters of estimation/):
/// shape, finite entries, symmetry and definiteness, each failure naming the argument.

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "ipend/core/check.hpp"
#include "ipend/core/types.hpp"

namespace ipend {
namespace detail {

inline std::string shape(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "x" + std::to_string(c);
}

/// Throws unless m is rows×cols (cols < 0: any) with finite entries: "B: expected 6x1, got 4x1".
template <typename Scalar>
void require_matrix(const char* name, const MatrixX<Scalar>& m, Eigen::Index rows,
                    Eigen::Index cols = -1) {
  if (m.rows() != rows || (cols >= 0 && m.cols() != cols))
    fail(name, "expected " + (cols >= 0 ? shape(rows, cols) : std::to_string(rows) + " rows") +
                   ", got " + shape(m.rows(), m.cols()));
  if (m.size() == 0) fail(name, "must not be empty");
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(value_of(m(i, j))))
        fail(std::string(name) + "(" + std::to_string(i) + "," + std::to_string(j) + ")",
             "must be finite, got " + format_number(value_of(m(i, j))));
}

template <typename Scalar>
void require_square(const char* name, const MatrixX<Scalar>& m) {
  if (m.rows() != m.cols()) fail(name, "must be square, got " + shape(m.rows(), m.cols()));
  require_matrix(name, m, m.rows(), m.rows());
}

/// (m + mᵀ)/2, exactly symmetric, into a new matrix: `m = 0.5 * (m + m.transpose())` would
/// read entries of m that the same assignment has already overwritten (Eigen evaluates it in
/// place).
template <typename Scalar>
MatrixX<Scalar> symmetric_part(const MatrixX<Scalar>& m) {
  return Scalar(0.5) * (m + m.transpose());
}

/// Throws unless m is symmetric (to 1e-10 relative) and positive semidefinite (definite when
/// `definite`); returns the symmetric part.
template <typename Scalar>
MatrixX<Scalar> require_symmetric(const char* name, const MatrixX<Scalar>& m, bool definite) {
  using std::abs;
  const Scalar scale = std::max(Scalar(1), Scalar(m.cwiseAbs().maxCoeff()));
  if (Scalar((m - m.transpose()).cwiseAbs().maxCoeff()) > Scalar(1e-10) * scale)
    fail(name, "must be symmetric");
  const MatrixX<Scalar> s = symmetric_part(m);
  const Eigen::SelfAdjointEigenSolver<MatrixX<Scalar>> es(s, Eigen::EigenvaluesOnly);
  const Scalar lo = es.eigenvalues().minCoeff();
  if (definite ? !(lo > Scalar(0)) : lo < -Scalar(1e-12) * scale)
    fail(name, std::string("must be symmetric positive ") +
                   (definite ? "definite" : "semidefinite") + ", smallest eigenvalue " +
                   format_number(value_of(lo)));
  return s;
}

}  // namespace detail
}  // namespace ipend
