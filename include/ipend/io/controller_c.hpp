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
/// With the EKF (ExtendedKalmanFilter), the update is the time-varying one of the covariance P
/// (Joseph form, S by Cholesky) and the prediction one RK4 step of the model's (M, h, q̈)
/// (io/equations/c.hpp's function) with F = ∂Φ/∂z by complex steps (Im Φ(ẑ + i 10⁻²⁰ e_j) /
/// 10⁻²⁰: exact to rounding, no cancellation), P⁻ = F P Fᵀ + Q; it includes <tgmath.h>
/// (<math.h> and <complex.h>) for the complex arithmetic.

#include <cctype>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ipend/control/plan.hpp"
#include "ipend/core/check.hpp"
#include "ipend/io/equations.hpp"
#include "ipend/io/equations/c.hpp"
#include "ipend/model/description.hpp"
#include "ipend/model/model.hpp"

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
  /// The filter is the EKF on the RK4 step (A, B, M, z_op unused): its model, its Q and R and
  /// its start covariance P0 (start: ẑ_0⁻).
  bool ekf = false;
  Description model;
  Eigen::MatrixXd Q, R, P0;
};

namespace detail {

/// A double literal (2.0, not 2), as the equations' C format prints it.
inline std::string c_number(double x) { return eq::CNotation().number(x); }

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
  detail::require_state_indices("measured", c.measured, nz);
  std::vector<bool> seen(static_cast<std::size_t>(nz), false);
  for (int i : c.measured) seen[static_cast<std::size_t>(i)] = true;
  if (c.filter && c.ekf) {
    if (c.model.links.size() != static_cast<std::size_t>(p.links))
      detail::fail("model", "has " + std::to_string(c.model.links.size()) + " links, the plan " + std::to_string(p.links));
    if (c.Q.rows() != nz || c.Q.cols() != nz || c.P0.rows() != nz || c.P0.cols() != nz)
      detail::fail("Q", "Q and P0 must be " + std::to_string(nz) + " x " + std::to_string(nz));
    if (c.R.rows() != m || c.R.cols() != m) detail::fail("R", "expected " + std::to_string(m) + " x " + std::to_string(m));
    if (c.start.size() != nz) detail::fail("start", "expected " + std::to_string(nz) + " entries");
  } else if (c.filter) {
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
  const bool ekf = c.filter && c.ekf, linear = c.filter && !c.ekf;
  const int nv = p.links + 1;
  std::string guard = N;
  for (char& ch : guard) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  guard += "_H";
  out << "/* " << N << ".h: a sampled controller written by ipend export-controller (docs/ESTIMATION.md).\n"
      << "   Call " << N << "_init(&s) once, then " << N << "_step(&s, y, &u) every " << detail::c_number(p.dt)
      << " s with y[" << m << "] the measured\n   states in the order of " << N
      << "_measured (indices into z = x, theta1..thetaN, x_dot, theta1_dot..).\n   C99, no allocation, "
      << (ekf ? "<tgmath.h> (<math.h>, <complex.h>)" : "<math.h>") << " only. */\n"
      << "#ifndef " << guard << "\n#define " << guard << "\n\n#include " << (ekf ? "<tgmath.h>" : "<math.h>") << "\n\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_NZ " << nz << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_NY " << m << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_ROWS " << p.rows() << "\n";
  out << "#define " << guard.substr(0, guard.size() - 2) << "_DELAY " << c.delay << "\n\n";
  out << "typedef struct {\n  double z_hat[" << nz << "]; /* the prediction of the next sample's state */\n"
      << "  double pending[" << std::max(1, c.delay) << "]; /* inputs computed, not yet applied */\n"
      << "  int head;\n  long k; /* samples taken, up to ROWS - 1 (the row in force) */\n"
      << (ekf ? "  double P[" + std::to_string(nz) + "][" + std::to_string(nz) + "]; /* the prediction's covariance */\n" : "")
      << "} " << N << "_state;\n\n";
  out << "static const int " << N << "_measured[" << m << "] = {";
  for (Eigen::Index i = 0; i < m; ++i) out << (i ? ", " : "") << c.measured[static_cast<std::size_t>(i)];
  out << "};\n";
  detail::c_array(out, N + "_z_ref[" + std::to_string(p.rows()) + "][" + std::to_string(nz) + "]",
                  p.z.transpose(), true);
  detail::c_array(out, N + "_u_ref[" + std::to_string(p.rows()) + "]", p.u, false);
  detail::c_array(out, N + "_K[" + std::to_string(p.rows()) + "][" + std::to_string(nz) + "]", p.K, true);
  if (ekf) {
    detail::c_array(out, N + "_Q[" + std::to_string(nz) + "][" + std::to_string(nz) + "]", c.Q, true);
    detail::c_array(out, N + "_R[" + std::to_string(m) + "][" + std::to_string(m) + "]", c.R, true);
    detail::c_array(out, N + "_P0[" + std::to_string(nz) + "][" + std::to_string(nz) + "]", c.P0, true);
    detail::c_array(out, N + "_start[" + std::to_string(nz) + "]", c.start, false);
    const Model<double> model(c.model);
    const bool factored = !model.uses_absolute_angles() && model.links() > equations_relative_expanded_max_links;
    out << "\n/* The model's M(q) qdd + h(q, qdot) = Q, solved for qdd (as ipend equations --format c), in\n"
           "   complex arithmetic for the complex-step Jacobian of the EKF's prediction. */\n";
    detail::eq::c_dynamics_function(out, detail::eq::ModelTerms(model, false, factored), N + "_dynamics",
                                    "double complex");
    const std::string T = detail::c_number(p.dt);
    out << "\n/* One RK4 step of the sample time from z with u held (ipend::rk4_step). */\n"
        << "static void " << N << "_rk4(const double complex z[" << nz << "], double u, double complex out["
        << nz << "]) {\n"
        << "  double complex stage[" << nz << "], slope[" << nz << "], sum[" << nz << "], M[" << nv * nv
        << "], h[" << nv << "], qdd[" << nv << "];\n"
        << "  const double half = 0.5 * " << T << ";\n"
        << "  const double c[4] = {0.0, half, half, " << T << "}, w[4] = {1.0, 2.0, 2.0, 1.0};\n"
        << "  int i, j;\n  for (j = 0; j < " << nz << "; ++j) sum[j] = slope[j] = 0.0;\n"
        << "  for (i = 0; i < 4; ++i) {\n"
        << "    for (j = 0; j < " << nz << "; ++j) stage[j] = i > 0 ? z[j] + c[i] * slope[j] : z[j];\n"
        << "    " << N << "_dynamics(stage, stage + " << nv << ", u, M, h, qdd);\n"
        << "    for (j = 0; j < " << nv << "; ++j) {\n      slope[j] = stage[" << nv << " + j];\n      slope["
        << nv << " + j] = qdd[j];\n    }\n"
        << "    for (j = 0; j < " << nz << "; ++j) sum[j] += w[i] * slope[j];\n  }\n"
        << "  for (j = 0; j < " << nz << "; ++j) out[j] = z[j] + (" << T << " / 6.0) * sum[j];\n}\n";
  }
  if (linear) {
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
      << (ekf ? "  for (i = 0; i < " + std::to_string(nz * nz) + "; ++i) s->P[i / " + std::to_string(nz) + "][i % " +
                    std::to_string(nz) + "] = " + N + "_P0[i / " + std::to_string(nz) + "][i % " + std::to_string(nz) + "];\n"
              : "")
      << "  s->head = 0;\n  s->k = 0;\n}\n\n";
  out << "/* One sample: 0, or 1 when the input is not finite or the filter's innovation covariance\n"
         "   is not positive definite (a NaN measurement, a diverged filter): then *u = 0 (no force)\n"
         "   and the controller must be re-initialized before it goes on. */\n";
  out << "static int " << N << "_step(" << N << "_state *s, const double y[" << m << "], double *u) {\n"
      << "  int i;\n" << (c.filter ? "  int j;\n" : "") << "  long r = s->k < " << p.rows() << " ? s->k : " << p.rows() - 1 << ";\n"
      << "  double uk, applied;\n";
  if (ekf) {
    const std::string Z = std::to_string(nz), Y = std::to_string(m), Mn = N + "_measured";
    out << "  int a, b, q;\n"
        << "  double PCt[" << Z << "][" << Y << "], S[" << Y << "][" << Y << "], L[" << Y << "][" << Y << "], gain[" << Z
        << "][" << Y << "], x[" << Y << "], innovation[" << Y << "];\n"
        << "  double IMC[" << Z << "][" << Z << "], W[" << Z << "][" << Z << "], F[" << Z << "][" << Z << "], MR[" << Z
        << "][" << Y << "], next[" << Z << "];\n"
        << "  double complex zc[" << Z << "], out[" << Z << "];\n"
        << "  /* update: S = C P C' + R = L L', gain = P C' S^-1, Joseph form */\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (a = 0; a < " << Y << "; ++a) PCt[i][a] = s->P[i][" << Mn << "[a]];\n"
        << "  for (a = 0; a < " << Y << "; ++a) for (b = 0; b < " << Y << "; ++b) S[a][b] = PCt[" << Mn << "[a]][b] + "
        << N << "_R[a][b];\n"
        << "  for (b = 0; b < " << Y << "; ++b) {\n    double d = S[b][b];\n"
        << "    for (q = 0; q < b; ++q) d -= L[b][q] * L[b][q];\n"
        << "    if (!(d > 0.0)) {\n      *u = 0.0;\n      return 1;\n    }\n    L[b][b] = sqrt(d);\n"
        << "    for (a = b + 1; a < " << Y << "; ++a) {\n      double e = S[a][b];\n"
        << "      for (q = 0; q < b; ++q) e -= L[a][q] * L[b][q];\n      L[a][b] = e / L[b][b];\n    }\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) {\n"
        << "    for (a = 0; a < " << Y << "; ++a) {\n      double e = PCt[i][a];\n"
        << "      for (q = 0; q < a; ++q) e -= L[a][q] * x[q];\n      x[a] = e / L[a][a];\n    }\n"
        << "    for (a = " << Y << " - 1; a >= 0; --a) {\n      double e = x[a];\n"
        << "      for (q = a + 1; q < " << Y << "; ++q) e -= L[q][a] * gain[i][q];\n      gain[i][a] = e / L[a][a];\n    }\n  }\n"
        << "  for (a = 0; a < " << Y << "; ++a) innovation[a] = y[a] - s->z_hat[" << Mn << "[a]];\n"
        << "  for (i = 0; i < " << Z << "; ++i) {\n    double correction = 0.0;\n"
        << "    for (a = 0; a < " << Y << "; ++a) correction += gain[i][a] * innovation[a];\n"
        << "    s->z_hat[i] += correction;\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) {\n    for (j = 0; j < " << Z << "; ++j) IMC[i][j] = i == j ? 1.0 : 0.0;\n"
        << "    for (a = 0; a < " << Y << "; ++a) IMC[i][" << Mn << "[a]] -= gain[i][a];\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (j = 0; j < " << Z << "; ++j) {\n    W[i][j] = 0.0;\n"
        << "    for (q = 0; q < " << Z << "; ++q) W[i][j] += IMC[i][q] * s->P[q][j];\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (a = 0; a < " << Y << "; ++a) {\n    MR[i][a] = 0.0;\n"
        << "    for (b = 0; b < " << Y << "; ++b) MR[i][a] += gain[i][b] * " << N << "_R[b][a];\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (j = 0; j < " << Z << "; ++j) {\n    double e = 0.0;\n"
        << "    for (q = 0; q < " << Z << "; ++q) e += W[i][q] * IMC[j][q];\n"
        << "    for (a = 0; a < " << Y << "; ++a) e += MR[i][a] * gain[j][a];\n    s->P[i][j] = e;\n  }\n";
  } else if (linear) {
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
  out << "  if (!isfinite(uk)) {\n    *u = 0.0;\n    return 1;\n  }\n";
  if (std::isfinite(p.u_max))
    out << "  if (uk > " << detail::c_number(p.u_max) << ") uk = " << detail::c_number(p.u_max) << ";\n"
        << "  if (uk < " << detail::c_number(-p.u_max) << ") uk = " << detail::c_number(-p.u_max) << ";\n";
  if (c.delay > 0)
    out << "  applied = s->pending[s->head];\n  s->pending[s->head] = uk;\n"
        << "  s->head = (s->head + 1) % " << c.delay << ";\n";
  else
    out << "  applied = uk;\n";
  if (ekf) {
    const std::string Z = std::to_string(nz);
    out << "  /* predict: one RK4 step, F by complex steps, P = F P F' + Q */\n"
        << "  for (j = 0; j < " << Z << "; ++j) zc[j] = s->z_hat[j];\n"
        << "  " << N << "_rk4(zc, applied, out);\n"
        << "  for (i = 0; i < " << Z << "; ++i) next[i] = creal(out[i]);\n"
        << "  for (q = 0; q < " << Z << "; ++q) {\n"
        << "    for (j = 0; j < " << Z << "; ++j) zc[j] = s->z_hat[j];\n"
        << "    zc[q] += 1e-20 * I;\n    " << N << "_rk4(zc, applied, out);\n"
        << "    for (i = 0; i < " << Z << "; ++i) F[i][q] = cimag(out[i]) / 1e-20;\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (j = 0; j < " << Z << "; ++j) {\n    W[i][j] = 0.0;\n"
        << "    for (q = 0; q < " << Z << "; ++q) W[i][j] += F[i][q] * s->P[q][j];\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) for (j = 0; j < " << Z << "; ++j) {\n    double e = " << N << "_Q[i][j];\n"
        << "    for (q = 0; q < " << Z << "; ++q) e += W[i][q] * F[j][q];\n    s->P[i][j] = e;\n  }\n"
        << "  for (i = 0; i < " << Z << "; ++i) s->z_hat[i] = next[i];\n";
  } else if (linear) {
    out << "  for (i = 0; i < " << nz << "; ++i) dz[i] = s->z_hat[i] - " << N << "_z_op[i];\n"
        << "  for (i = 0; i < " << nz << "; ++i) {\n    next[i] = 0.0;\n"
        << "    for (j = 0; j < " << nz << "; ++j) next[i] += " << N << "_A[i][j] * dz[j];\n"
        << "    next[i] += (applied - " << detail::c_number(c.u_op) << ") * " << N << "_B[i];\n  }\n"
        << "  for (i = 0; i < " << nz << "; ++i) s->z_hat[i] = " << N << "_z_op[i] + next[i];\n";
  }
  out << "  if (s->k < " << p.rows() - 1 << ") s->k += 1;\n  *u = applied;\n  return 0;\n}\n\n#endif /* " << guard
      << " */\n";
}

}  // namespace ipend
