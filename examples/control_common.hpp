// SPDX-License-Identifier: MIT
#pragma once
// Shared by the control_* examples: LQR state feedback about the upright equilibrium, run on the
// full nonlinear model, and the settling time of a run.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ipend/control/lqr.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/io/json.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/integration/simulate.hpp>
#include <string>
#include <vector>

namespace control_example {

/// a wrapped into (−π, π].
inline double wrap(double a) {
  a = std::fmod(a + EIGEN_PI, 2 * EIGEN_PI);
  if (a <= 0) a += 2 * EIGEN_PI;
  return a - EIGEN_PI;
}

/// A continuous LQR design at the upright: u = −K e, e = z − z* with angle errors wrapped.
struct Balancer {
  Eigen::VectorXd z_star;
  Eigen::RowVectorXd K;
  Eigen::VectorXcd closed_loop;
  double force_limit = 0;  ///< |F| ≤ limit when > 0 (actuator saturation)

  Balancer(const ipend::Model<double>& model, const Eigen::VectorXd& q_diag, double r) {
    const int nv = model.nv();
    const ipend::Equilibrium<double> up = ipend::equilibrium(model, "upright");
    z_star = Eigen::VectorXd::Zero(2 * nv);
    z_star.head(nv) = up.q;
    const ipend::Linearization<double> lin = ipend::linearize(model, up.q);
    const ipend::Lqr<double> l = ipend::lqr(lin.A, lin.B, Eigen::MatrixXd(q_diag.asDiagonal()),
                                            Eigen::MatrixXd::Constant(1, 1, r));
    K = l.K.row(0);
    closed_loop = l.closed_loop_eigenvalues;
  }

  /// e = z − z*, angles wrapped into (−π, π].
  Eigen::VectorXd error(const ipend::StateRef& z) const {
    Eigen::VectorXd e = z - z_star;
    const int nv = static_cast<int>(z.size() / 2);
    for (int i = 1; i < nv; ++i) e(i) = wrap(e(i));
    return e;
  }

  double force(const ipend::StateRef& z) const {
    double u = -K.dot(error(z));
    if (force_limit > 0) u = std::max(-force_limit, std::min(force_limit, u));
    return u;
  }

  ipend::InputSignal input() const {
    return ipend::InputSignal([this](double, const ipend::StateRef& z) { return force(z); });
  }
};

/// Settling time: the first sample time after which every angle error stays within `angle_tol`
/// [rad] and the cart within `x_tol` [m] of the target; NaN if the last sample is outside.
inline double settling_time(const ipend::RecordedRun& tr, const Balancer& b, double angle_tol,
                            double x_tol) {
  double settled = std::nan("");
  for (std::size_t k = tr.size(); k-- > 0;) {
    const Eigen::VectorXd e = b.error(tr.z[k]);
    const int nv = static_cast<int>(e.size() / 2);
    bool inside = std::abs(e(0)) <= x_tol;
    for (int i = 1; i < nv; ++i) inside = inside && std::abs(e(i)) <= angle_tol;
    if (!inside) break;
    settled = tr.t[k];
  }
  return settled;
}

inline void write_csv(const std::string& path, const ipend::RecordedRun& tr, int links) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  const std::vector<std::string> c = ipend::csv_columns(links);
  for (std::size_t i = 0; i < c.size(); ++i) out << (i ? "," : "") << c[i];
  out << '\n';
  for (std::size_t k = 0; k < tr.size(); ++k) {
    out << ipend::format_number(tr.t[k]);
    for (Eigen::Index i = 0; i < tr.z[k].size(); ++i)
      out << ',' << ipend::format_number(tr.z[k](i));
    out << ',' << ipend::format_number(tr.force[k]) << ',' << ipend::format_number(tr.kinetic[k])
        << ',' << ipend::format_number(tr.potential[k]) << '\n';
  }
}

inline std::string model_file(const char* name) {
  return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name;
}

/// The output folder from argv[1] (default results/control), created.
inline std::string output_dir(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "results/control";
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace control_example
