// SPDX-License-Identifier: MIT
#pragma once

/// The sampled controller as one C99 header (`ipend export-controller`, docs/ESTIMATION.md):
/// fixed-size arrays, no allocation, nothing beyond <math.h>. NAME_init(&state) before the
/// first sample; NAME_step(&state, y, &u) at every sample t_k = t0 + k T with the measurements
/// y[m] (the states `measured`, in that order): the steady-state Kalman filter's update
/// ẑ_k = ẑ_k⁻ + M (y_k − C ẑ_k⁻) (or, without a filter, ẑ_k = y_k), the plan's row
/// r = min(k, rows − 1): u_k = clamp(u*_r − K_r (ẑ_k − z*_r), ±u_max) with angle errors
/// wrapped into (−π, π], the input delay ū_k = u_{k−K}, the prediction
/// ẑ_{k+1}⁻ = z_op + A (ẑ_k − z_op) + B (ū_k − u_op); *u = ū_k. The arithmetic is the
/// library's (Plan::control, KalmanFilter, simulate_output_feedback) in the same order.

#include <cctype>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ipend/control/plan.hpp"
#include "ipend/core/check.hpp"

namespace ipend {

/// What export_controller_c writes: the plan (rows of z*, u*, K; dt, u_max, links), the
/// measured states, the delay, and optionally a steady-state filter (A, B, M about z_op, u_op,
/// started at ẑ_0⁻ = start).
struct ControllerExport {
  std::string name = "ipend_controller";  ///< C identifier prefix of every name
  Plan plan;
  std::vector<int> measured;
  int delay = 0;
  bool filter = false;
  Eigen::MatrixXd A, B, M;
  Eigen::VectorXd z_op, start;
  double u_op = 0.0;
};

namespace detail {

inline std::string c_number(double x) {
  std::string s = format_number(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a double literal
  return s;
}

inline void c_array(std::ostream& out, const std::string& declaration, const Eigen::MatrixXd& m, bool matrix) {
  out << "static const double " << declaration << " = {";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out << (i ? ",\n    " : "\n    ") << (matrix ? "{" : "");
    for (Eigen::Index j = 0; j < m.cols(); ++j) out << (j ? ", " : "") << c_number(m(i, j));
    out << (matrix ? "}" : "");
  }
  out << "};\n";
}

}  // namespace detail

/// Writes the C99 header of the controller `c`. Throws InvalidArgument naming the field: a name
/// that is not a C identifier, an empty plan, a measured index outside z or repeated, no filter
/// and a state not measured, a delay < 0, filter matrices of the wrong shapes.
inline void export_controller_c(std::ostream& out, const ControllerExport& c) {
  const Plan& p = c.plan;
  const int nz = 2 * p.links + 2;
  const Eigen::Index m = static_cast<Eigen::Index>(c.measured.size());
  bool identifier = !c.name.empty() && !std::isdigit(static_cast<unsigned char>(c.name[0]));
  for (char ch : c.name) identifier = identifier && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
  if (!identifier) detail::fail("name", "must be a C identifier (letters, digits, _), got '" + shown(c.name) + "'");
  if (p.rows() == 0 || p.z.rows() != nz || p.K.cols() != nz || p.z.cols() != p.rows() || p.K.rows() != p.rows())
    detail::fail("plan", "must have rows of z* (" + std::to_string(nz) + " entries), u* and K");
  if (!(p.dt > 0)) detail::fail("plan.dt", "must be > 0, got " + format_number(p.dt));
  if (c.delay < 0) detail::fail("delay", "must be >= 0 samples, got " + std::to_string(c.delay));
  if (m == 0) detail::fail("measured", "must list at least one state, got none");
  std::vector<bool> seen(static_cast<std::size_t>(nz), false);
  for (std::size_t k = 0; k < c.measured.size(); ++k) {
    const int i = c.measured[k];
    if (i < 0 || i >= nz || seen[static_cast<std::size_t>(i)])
      detail::fail("measured[" + std::to_string(k) + "]", "must be a new index in [0, " + std::to_string(nz - 1) +
                                                               "], got " + std::to_string(i));
    seen[static_cast<std::size_t>(i)] = true;
  }
  if (c.filter) {
    if (c.A.rows() != nz || c.A.cols() != nz) detail::fail("A", "expected " + std::to_string(nz) + " x " + std::to_string(nz));
    if (c.B.rows() != nz || c.B.cols() != 1) detail::fail("B", "expected " + std::to_string(nz) + " x 1");
    if (c.M.rows() != nz || c.M.cols() != m)
      detail::fail("M", "expected " + std::to_string(nz) + " x " + std::to_string(m));
    if (c.z_op.size() != nz || c.start.size() != nz) detail::fail("z_op", "expected " + std::to_string(nz) + " entries");
  } else {
    for (int i = 0; i < nz; ++i)
      if (!seen[static_cast<std::size_t>(i)])
        detail::fail("measured", "state " + std::to_string(i) +
                                     " is not measured: without a filter the controller needs every state");
  }
  const std::string& N = c.name;
  std::string guard = N;
  for (char& ch : guard) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  guard += "_H";
  out << "/* " << N << ".h: a sampled controller written by ipend export-controller (docs/ESTIMATION.md).\n"
      << "   Call " << N << "_init(&s) once, then " << N << "_step(&s, y, &u) every " << detail::c_number(p.dt)
      << " s with y[" << m << "] the measured\n   states in the order of " << N
      << "_measured (indices into z = x, theta1..thetaN, x_dot, theta1_dot..).\n   C99, no allocation, "
         "<math.h> only. */\n"
      << "#ifndef " << guard << "\n#define " << guard << "\n\n#include <math.h>\n\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_NZ " << nz << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_NY " << m << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_ROWS " << p.rows() << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_DELAY " << c.delay << "\n\n";
  out << "typedef struct {\n  double z_hat[" << nz << "]; /* the prediction of the next sample's state */\n"
      << "  double pending[" << std::max(1, c.delay) << "]; /* inputs computed, not yet applied */\n"
      << "  int head;\n  long k; /* samples taken */\n} " << N << "_state;\n\n";
  out << "static const int " << N << "_measured[" << m << "] = {";
  for (Eigen::Index i = 0; i < m; ++i) out << (i ? ", " : "") << c.measured[static_cast<std::size_t>(i)];
  out << "};\n";
  detail::c_array(out, N + "_z_ref[" + std::to_string(p.rows()) + "][" + std::to_string(nz) + "]",
                  p.z.transpose(), true);
  detail::c_array(out, N + "_u_ref[" + std::to_string(p.rows()) + "]", p.u, false);
  detail::c_array(out, N + "_K[" + std::to_string(p.rows()) + "][" + std::to_string(nz) + "]", p.K, true);
  if (c.filter) {
    detail::c_array(out, N + "_A[" + std::to_string(nz) + "][" + std::to_string(nz) + "]", c.A, true);
    detail::c_array(out, N + "_B[" + std::to_string(nz) + "]", c.B, false);
    detail::c_array(out, N + "_M[" + std::to_string(nz) + "][" + std::to_string(m) + "]", c.M, true);
    detail::c_array(out, N + "_z_op[" + std::to_string(nz) + "]", c.z_op, false);
    detail::c_array(out, N + "_start[" + std::to_string(nz) + "]", c.start, false);
  }
  const std::string pi = detail::c_number(EIGEN_PI), two_pi = detail::c_number(2 * EIGEN_PI);
  out << "\nstatic double " << N << "_wrap(double a) {\n"
      << "  a = a - " << two_pi << " * floor(a / " << two_pi << ");\n"
      << "  if (a > " << pi << ") a -= " << two_pi << ";\n  return a;\n}\n\n";
  out << "static void " << N << "_init(" << N << "_state *s) {\n  int i;\n"
      << "  for (i = 0; i < " << nz << "; ++i) s->z_hat[i] = " << (c.filter ? N + "_start[i]" : "0.0") << ";\n"
      << "  for (i = 0; i < " << std::max(1, c.delay) << "; ++i) s->pending[i] = 0.0;\n"
      << "  s->head = 0;\n  s->k = 0;\n}\n\n";
  out << "static void " << N << "_step(" << N << "_state *s, const double y[" << m << "], double *u) {\n"
      << "  int i;\n" << (c.filter ? "  int j;\n" : "") << "  long r = s->k < " << p.rows() << " ? s->k : " << p.rows() - 1 << ";\n"
      << "  double uk, applied;\n";
  if (c.filter) {
    out << "  double innovation[" << m << "], dz[" << nz << "], next[" << nz << "];\n"
        << "  for (i = 0; i < " << m << "; ++i) innovation[i] = y[i] - s->z_hat[" << N << "_measured[i]];\n"
        << "  for (i = 0; i < " << nz << "; ++i) {\n    double correction = 0.0;\n"
        << "    for (j = 0; j < " << m << "; ++j) correction += " << N << "_M[i][j] * innovation[j];\n"
        << "    s->z_hat[i] += correction;\n  }\n";
  } else {
    out << "  for (i = 0; i < " << m << "; ++i) s->z_hat[" << N << "_measured[i]] = y[i];\n";
  }
  out << "  uk = " << N << "_u_ref[r];\n"
      << "  for (i = 0; i < " << nz << "; ++i) {\n    double e = s->z_hat[i] - " << N << "_z_ref[r][i];\n"
      << "    if (i >= 1 && i <= " << p.links << ") e = " << N << "_wrap(e);\n"
      << "    uk -= " << N << "_K[r][i] * e;\n  }\n";
  if (std::isfinite(p.u_max))
    out << "  if (uk > " << detail::c_number(p.u_max) << ") uk = " << detail::c_number(p.u_max) << ";\n"
        << "  if (uk < " << detail::c_number(-p.u_max) << ") uk = " << detail::c_number(-p.u_max) << ";\n";
  if (c.delay > 0)
    out << "  applied = s->pending[s->head];\n  s->pending[s->head] = uk;\n"
        << "  s->head = (s->head + 1) % " << c.delay << ";\n";
  else
    out << "  applied = uk;\n";
  if (c.filter) {
    out << "  for (i = 0; i < " << nz << "; ++i) dz[i] = s->z_hat[i] - " << N << "_z_op[i];\n"
        << "  for (i = 0; i < " << nz << "; ++i) {\n    next[i] = 0.0;\n"
        << "    for (j = 0; j < " << nz << "; ++j) next[i] += " << N << "_A[i][j] * dz[j];\n"
        << "    next[i] += (applied - " << detail::c_number(c.u_op) << ") * " << N << "_B[i];\n  }\n"
        << "  for (i = 0; i < " << nz << "; ++i) s->z_hat[i] = " << N << "_z_op[i] + next[i];\n";
  }
  out << "  s->k += 1;\n  *u = applied;\n}\n\n#endif /* " << guard << " */\n";
}

}  // namespace ipend
