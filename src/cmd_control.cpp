// SPDX-License-Identifier: MIT
// `ipend linearize`, `ipend equilibria`, `ipend lqr`, `ipend place`, `ipend kalman`: the
// linearization, the 2^n equilibria, an LQR, a pole placement and a steady-state Kalman filter
// of a model file, as JSON (docs/CONTROL.md).
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <ipend/control/equilibria.hpp>
#include <ipend/control/kalman.hpp>
#include <ipend/control/lqr.hpp>
#include <ipend/control/place.hpp>
#include <ipend/io/json.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/integration/step.hpp>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_control {
namespace {

using ipend::cli::UsageError;
using Json = nlohmann::ordered_json;

using ipend::cli::parse_number;

Json vec(const Eigen::VectorXd& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

Json mat(const Eigen::MatrixXd& m) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) j.push_back(vec(m.row(i).transpose()));
  return j;
}

Json complex_list(const ipend::VectorXc<double>& l) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < l.size(); ++i) j.push_back(Json::array({l(i).real(), l(i).imag()}));
  return j;
}

/// Throws naming the result (A or B) if m is not finite at the operating point q: the operating
/// point, or the model's own numbers, too large for double precision.
void require_finite(const ipend::Model<double>& model, const Eigen::VectorXd& q,
                    const Eigen::MatrixXd& m, const char* name) {
  ipend::cli::require_finite_result(model, q, m, name,
                                    "the operating point is too large for double precision");
}

/// The operating point from --at (an equilibrium name, or n + 1 comma-separated positions),
/// --v and --u.
struct Point {
  std::string at = "upright", v, u;
  CLI::Option *v_opt = nullptr, *u_opt = nullptr, *dt_opt = nullptr, *progress_opt = nullptr;
  std::string dt;
  bool pretty = false;
};

struct OperatingPoint {
  std::string name;  // empty unless --at named an equilibrium
  Eigen::VectorXd q, v;
  double u = 0.0;
};

OperatingPoint operating_point(const ipend::Model<double>& model, const Point& p) {
  OperatingPoint op;
  op.q = ipend::cli::positions(model, "--at", p.at, &op.name);
  op.v = p.v_opt->count() ? ipend::cli::rates(model.links(), "--v", p.v)
                          : Eigen::VectorXd::Zero(model.nv());
  if (p.u_opt->count()) op.u = parse_number("--u", p.u);
  return op;
}

/// ż = (v, q̈) at the operating point when it is not a rest point (|ż| > 1e-9 of the scale of
/// the Jacobians), else empty.
Eigen::VectorXd motion_at(const OperatingPoint& op, const ipend::Data<double>& data) {
  const double scale =
      std::max({1.0, data.dqdd_dq.cwiseAbs().maxCoeff(), data.dqdd_dv.cwiseAbs().maxCoeff()});
  if (std::max(op.v.cwiseAbs().maxCoeff(), data.qdd.cwiseAbs().maxCoeff()) <= 1e-9 * scale)
    return Eigen::VectorXd();
  Eigen::VectorXd f(2 * op.v.size());
  f << op.v, data.qdd;
  return f;
}

/// The sample time of --sample-time (alias --dt), > 0.
double sample_time(const Point& p) {
  const double dt = parse_number("--sample-time", p.dt);
  if (!(dt > 0)) throw UsageError("--sample-time: must be > 0, got " + ipend::format_number(dt));
  return dt;
}

/// A stage of a long computation on stderr: with --progress, or by default on a terminal for
/// models above `links` links.
void stage(const Point& p, int model_links, int links, const std::string& what) {
  const bool on = p.progress_opt->count() ? true : (model_links > links && isatty(fileno(stderr)));
  if (on) std::fprintf(stderr, "ipend: %s ...\n", what.c_str());
}

void add_point_options(CLI::App& app, Point& p) {
  app.add_option(
      "--at,--q", p.at,
      "operating point (--q is an alias): upright (default), downward, a mixed equilibrium like "
      "up-down (links from the cart outward), or positions x,theta_1,...,theta_n");
  p.v_opt = app.add_option("--v", p.v, "velocities xdot,thetadot_1,...; default all 0");
  p.u_opt = app.add_option("--u", p.u,
                           "input at the operating point, default 0: cart force F [N] (cart "
                           "acceleration [m/s^2] for \"input\": \"acceleration\" models)");
  p.dt_opt = app.add_option("--sample-time,--dt", p.dt,
                            "sample time Ts [s]: discretize with a zero-order hold (A, B become "
                            "Ad = e^(A Ts), Bd); --dt is the old spelling");
  p.progress_opt = app.add_flag("--progress",
                                "name each long stage on stderr (default: on a terminal, above "
                                "200 links)");
  app.add_flag("--pretty", p.pretty, "indented JSON (default: one line)");
}

Json point_json(const OperatingPoint& op, const ipend::Model<double>& model) {
  Json j;
  if (!op.name.empty()) j["equilibrium"] = op.name;
  j["q"] = vec(op.q);
  j["v"] = vec(op.v);
  j["u"] = op.u;
  j["input"] = ipend::to_string(model.input());
  return j;
}

// ---- linearize -------------------------------------------------------------------------------

struct LinearizeOptions {
  std::string model, measure, discretization = "zoh";
  Point point;
  CLI::Option *measure_opt = nullptr, *analysis_opt = nullptr, *discretization_opt = nullptr;
  bool no_analysis = false;
};

std::vector<int> parse_indices(const std::string& name, const std::string& text) {
  std::vector<int> idx;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string t = text.substr(start, comma - start);
    int i = 0;
    const std::from_chars_result r = std::from_chars(t.data(), t.data() + t.size(), i);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || t.empty())
      throw UsageError(name + ": '" + ipend::json_fields::printable(t) + "' is not a state index");
    idx.push_back(i);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return idx;
}

/// A matrix as JSON rows, entry (i, j) from at(i, j) as the shortest text that reads back to it
/// (no "-0"; always with a point or an exponent), written straight to out a row at a time (A of a 1000-link model has 4 million
/// entries: no JSON tree of them is built).
template <typename At>
void write_rows(std::ostream& out, Eigen::Index rows, Eigen::Index cols, const At& at) {
  std::string line;
  char number[32];
  out << '[';
  for (Eigen::Index i = 0; i < rows; ++i) {
    line.assign(i ? ",[" : "[");
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (j) line += ',';
      const double x = at(i, j);
      const std::to_chars_result r =
          std::to_chars(number, number + sizeof number, x == 0.0 ? 0.0 : x);
      line.append(number, r.ptr);
      // A real as a real, as the JSON library prints it ("0.0", not "0"): a reader gets floats
      // from the one-line and the --pretty output alike.
      if (std::find_if(number, r.ptr, [](char ch) { return ch == '.' || ch == 'e'; }) == r.ptr) line += ".0";
    }
    line += ']';
    out.write(line.data(), static_cast<std::streamsize>(line.size()));
  }
  out << ']';
}

/// Links up to which `linearize` adds eigenvalues and the controllability test by default (both
/// O(n³): 0.05 s at 100 links, a minute and a half at 1000); --analysis forces them.
constexpr int analysis_max_links = 100;

void run_linearize(const LinearizeOptions& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  const OperatingPoint op = operating_point(model, o.point);
  const int nv = model.nv(), nz = 2 * nv;
  const bool discrete = o.point.dt_opt->count() > 0;
  if (o.discretization_opt->count() && !discrete)
    throw UsageError("--discretization: needs --sample-time");
  const double dt = discrete ? sample_time(o.point) : 0.0;
  const std::vector<int> measured =
      o.measure_opt->count() ? parse_indices("--measure", o.measure) : std::vector<int>();
  ipend::cli::warn_ill_conditioned("linearize", ipend::mass_matrix_condition_estimate(model, op.q),
                                   "at the operating point");
  const int n = model.links();
  stage(o.point, n, 200, "linearize: derivatives of a " + std::to_string(n) + "-link model");
  ipend::Data<double> data(model);
  ipend::forward_dynamics_derivatives(model, data, op.q, op.v, op.u);
  require_finite(model, op.q, data.dqdd_dq, "A");
  require_finite(model, op.q, data.dqdd_dv, "A");
  require_finite(model, op.q, data.dqdd_du, "B");
  const bool analysis =
      o.analysis_opt->count() ? true : (!o.no_analysis && model.links() <= analysis_max_links);
  if (!analysis && !o.no_analysis)
    std::cerr << "ipend: linearize: " << model.links() << " links > " << analysis_max_links
              << ": eigenvalues and controllability skipped (O(n^3); --analysis adds them)\n";
  Json j = point_json(op, model);
  // The dense A, B only where something needs them (--dt, the analysis, --measure).
  Eigen::MatrixXd A, B;
  if (discrete || analysis || o.measure_opt->count()) {
    const ipend::Linearization<double> lin = ipend::linearize(model, op.q, op.v, op.u);
    A = lin.A;
    B = lin.B;
  }
  if (discrete) {
    stage(o.point, n, 200, "linearize: " + o.discretization + " discretization");
    if (o.discretization == "zoh") {
      try {
        const ipend::DiscreteSystem<double> d = ipend::c2d(A, B, dt);
        A = d.A;
        B = d.B;
      } catch (const ipend::InvalidArgument& e) {
        throw ipend::cli::option_error(e, {{"dt", "--sample-time"}});
      }
    } else {
      // One step of the integrator from z* with u* held: z⁺ ≈ Φ(z*, u*) + A δz + B δu.
      ipend::StepData<double> step(model);
      Eigen::VectorXd z(nz);
      z << op.q, op.v;
      const auto overflow = [&](const std::string& detail) {
        return UsageError("--sample-time: one " + o.discretization + " step of " +
                          ipend::format_number(dt) +
                          " s from the operating point (--at, --v, --u) leaves the range of a "
                          "double" +
                          detail + "; give a smaller --u, --v or sample time");
      };
      try {
        if (o.discretization == "rk4")
          ipend::rk4_step_derivatives(model, step, z, op.u, dt);
        else
          ipend::semi_implicit_euler_step_derivatives(model, step, z, op.u, dt);
      } catch (const ipend::InvalidArgument& e) {
        // An inner stage of the step left double precision ("v[0]: must be finite, got nan").
        throw overflow(std::string(" (") + e.what() + ")");
      }
      if (!step.A.allFinite() || !step.B.allFinite()) throw overflow("");
      A = step.A;
      B = step.B;
    }
    // (zoh: c2d itself refuses an e^(A dt) that overflows.)
    j["dt"] = dt;
    j["discretization"] = o.discretization;
  }
  const Eigen::VectorXd zdot = motion_at(op, data);
  if (zdot.size()) j["zdot"] = vec(zdot);  // not an equilibrium: ż(z*, u*) ≠ 0
  Json tail;
  if (analysis) {
    stage(o.point, n, 200, "linearize: eigenvalues and controllability (O(n^3))");
    tail["eigenvalues"] = complex_list(ipend::poles(A));
    const ipend::RankTest<double> c = ipend::controllability(A, B);
    tail["controllable"] = c.full;
    tail["controllability_rank"] = c.rank;
    tail["controllability_singular_values"] = vec(c.singular_values);
  }
  if (o.measure_opt->count()) {
    const ipend::OutputMatrices<double> out = ipend::output_matrices(model, measured);
    tail["C"] = mat(out.C);
    tail["D"] = mat(out.D);
    const ipend::RankTest<double> ob = ipend::observability(A, out.C);
    tail["observable"] = ob.full;
    tail["observability_rank"] = ob.rank;
    tail["observability_singular_values"] = vec(ob.singular_values);
  }
  // {point fields, "A": …, "B": …, analysis fields}: the small parts through the JSON library,
  // A and B streamed.
  if (o.point.pretty) {  // through the JSON library: fine for the models one reads indented
    Eigen::MatrixXd Af = A, Bf = B;
    if (!discrete && !(analysis || o.measure_opt->count())) {
      const ipend::Linearization<double> lin = ipend::linearize(model, op.q, op.v, op.u);
      Af = lin.A;
      Bf = lin.B;
    }
    j["A"] = mat(Af);
    j["B"] = mat(Bf);
    for (auto it = tail.begin(); it != tail.end(); ++it) j[it.key()] = it.value();
    std::cout << ipend::cli::json_text(j, true) << "\n";
    return;
  }
  std::string head = ipend::cli::json_text(j, false);
  head.pop_back();
  std::cout << head << ",\"A\":";
  if (discrete) {
    write_rows(std::cout, nz, nz, [&](Eigen::Index r, Eigen::Index c) { return A(r, c); });
  } else {
    write_rows(std::cout, nz, nz, [&](Eigen::Index r, Eigen::Index c) {
      if (r < nv) return c == nv + r ? 1.0 : 0.0;
      return c < nv ? data.dqdd_dq(r - nv, c) : data.dqdd_dv(r - nv, c - nv);
    });
  }
  std::cout << ",\"B\":";
  if (discrete)
    write_rows(std::cout, nz, 1, [&](Eigen::Index r, Eigen::Index) { return B(r, 0); });
  else
    write_rows(std::cout, nz, 1,
               [&](Eigen::Index r, Eigen::Index) { return r < nv ? 0.0 : data.dqdd_du(r - nv); });
  if (!tail.empty()) {
    const std::string rest = ipend::cli::json_text(tail, false);
    std::cout << ',' << rest.substr(1, rest.size() - 2);
  }
  std::cout << "}\n";
}

const ipend::cli::Registration linearize_reg{
    {"linearize",
     "Print the exact linearization zdot = A (z - z*) + B (u - u*) of a model at a state, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<LinearizeOptions>();
       app.footer(
           "Prints one JSON object {\"equilibrium\": name (when --at names one), \"q\", \"v\", "
           "\"u\", \"input\", [\"dt\", \"discretization\"], [\"zdot\" when not at rest], \"A\": "
           "[[...]], \"B\": "
           "[[...]], \"eigenvalues\": [[re, im], ...], \"controllable\": true|false, "
           "\"controllability_rank\", \"controllability_singular_values\", and with --measure "
           "\"C\", \"D\", \"observable\", ...} on one line. State z = (x, theta_1..theta_n, "
           "xdot, thetadot_1..), angles in the model's frame; A and B are exact (analytic "
           "derivatives). Eigenvalues sorted by descending real part; above 100 links the "
           "eigenvalues and controllability fields are left out (O(n^3)) unless --analysis.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend linearize examples/models/double.json --at upright --sample-time 0.01");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       add_point_options(app, o->point);
       o->measure_opt = app.add_option(
           "--measure", o->measure,
           "measured state indices into z, e.g. 0,1,2 for x, theta_1, theta_2: adds C, D and "
           "observability");
       o->analysis_opt = app.add_flag(
           "--analysis", "add eigenvalues and controllability above 100 links too (O(n^3))");
       o->discretization_opt =
           app.add_option("--discretization", o->discretization,
                          "with --dt: zoh (default, exact zero-order hold Ad = e^(A Ts)), rk4 or "
                          "euler (the Jacobians of one RK4 or semi-implicit Euler step of the "
                          "nonlinear model, as MPC and DDP use)")
               ->check(CLI::IsMember({"zoh", "rk4", "euler"}));
       app.add_flag("--no-analysis", o->no_analysis, "leave eigenvalues and controllability out")
           ->excludes(o->analysis_opt);
       return [o]() { run_linearize(*o); };
     }}};

// ---- equilibria ------------------------------------------------------------------------------

struct EquilibriaOptions {
  std::string model;
  bool pretty = false;
};

void run_equilibria(const EquilibriaOptions& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  Json all = Json::array();
  for (const ipend::Equilibrium<double>& e : ipend::equilibria(model)) {
    Json j;
    j["name"] = e.name;
    j["q"] = vec(e.q);
    j["unstable_modes"] = e.unstable_modes;
    j["stable"] = e.stable;
    j["eigenvalues"] = complex_list(e.eigenvalues);
    all.push_back(j);
  }
  std::cout << ipend::cli::json_text(all, o.pretty) << "\n";
}

const ipend::cli::Registration equilibria_reg{
    {"equilibria",
     "List the 2^n equilibria (each link up or down) with their unstable-mode count, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<EquilibriaOptions>();
       app.footer(
           "Prints one JSON array [{\"name\": \"upright\", \"q\": [...], \"unstable_modes\": k, "
           "\"stable\": true|false, \"eigenvalues\": [[re, im], ...]}, ...] on one line, upright "
           "first, downward last. Mixed equilibria are named per link from the cart outward "
           "(\"up-down\": link 1 up, link 2 down). unstable_modes counts eigenvalues of A with "
           "Re > 1e-7 max(1, max|lambda|); stable means none (the cart position is always a "
           "neutral mode, lambda = 0). At most 12 links.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend equilibria examples/models/double.json");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md; - for stdin)")
           ->required();
       app.add_flag("--pretty", o->pretty, "indented JSON (default: one line)");
       return [o]() { run_equilibria(*o); };
     }}};

// ---- lqr, place, kalman ----------------------------------------------------------------------

/// Refuses an operating point that is not a rest point (ż(z*, u*) ≠ 0): a design about it (`why`)
/// would not hold there.
void require_equilibrium(const ipend::Model<double>& model, const OperatingPoint& op,
                         const std::string& why) {
  ipend::Data<double> data(model);
  ipend::forward_dynamics_derivatives(model, data, op.q, op.v, op.u);
  const Eigen::VectorXd zdot = motion_at(op, data);
  if (zdot.size() == 0) return;
  std::string shown;
  for (Eigen::Index i = 0; i < zdot.size() && i < 8; ++i)
    shown += (i ? "," : "") + ipend::format_number(zdot(i));
  if (zdot.size() > 8) shown += ",...";
  throw UsageError("--at: the operating point is not an equilibrium (zdot = [" + shown +
                   "], not 0): " + why +
                   "; give an equilibrium name (upright, downward, ...) or `ipend linearize` for "
                   "the linearization");
}

/// The linearization at the point (A, B), discretized with a zero-order hold for a sample time
/// dt > 0 (dt = 0: continuous), for lqr, place and kalman.
ipend::DiscreteSystem<double> design_system(const ipend::Model<double>& model,
                                            const OperatingPoint& op, double dt) {
  const ipend::Linearization<double> lin = ipend::linearize(model, op.q, op.v, op.u);
  require_finite(model, op.q, lin.A, "A");
  if (!(dt > 0)) {
    ipend::DiscreteSystem<double> d;
    d.A = lin.A;
    d.B = lin.B;
    return d;
  }
  try {
    return ipend::c2d(lin, dt);
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::option_error(e, {{"dt", "--sample-time"}});
  }
}

/// A library error of a design as the option it comes from.
UsageError design_error(const ipend::InvalidArgument& e) {
  return ipend::cli::option_error(e, {{"poles", "--poles"},
                                      {"A, B", "--at"},
                                      {"C", "--measure"},
                                      {"Q", "--process-noise"},
                                      {"R", "--measurement-noise"}});
}


struct LqrOptions {
  std::string model, q_diag, r = "1";
  Point point;
  CLI::Option* q_opt = nullptr;
};

void run_lqr(const LqrOptions& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  const int nz = 2 * model.nv();
  const OperatingPoint op = operating_point(model, o.point);
  Eigen::VectorXd qd = Eigen::VectorXd::Ones(nz);
  if (o.q_opt->count()) {
    qd = ipend::cli::parse_number_list("--q-diag", o.q_diag);
    ipend::cli::require_size("--q-diag", qd, nz, "one weight per state entry x, theta.., xdot, ..");
  }
  for (Eigen::Index i = 0; i < nz; ++i)
    if (qd(i) < 0)
      throw UsageError("--q-diag: entry " + std::to_string(i) + " must be >= 0, got " +
                       ipend::format_number(qd(i)));
  const double r = parse_number("--r", o.r);
  if (!(r > 0)) throw UsageError("--r: must be > 0, got " + ipend::format_number(r));
  const double dt = o.point.dt_opt->count() ? sample_time(o.point) : 0.0;
  ipend::cli::warn_ill_conditioned("lqr", ipend::mass_matrix_condition_estimate(model, op.q),
                                   "at the operating point");
  require_equilibrium(model, op, "an LQR about it cannot hold the state there");
  stage(o.point, model.links(), 200, "lqr: linearization");
  const ipend::DiscreteSystem<double> sys = design_system(model, op, dt);
  stage(o.point, model.links(), 200, "lqr: Riccati equation (O(n^3))");
  const Eigen::MatrixXd Q = qd.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, r);
  Json j = point_json(op, model);
  const ipend::Lqr<double> l = dt > 0 ? ipend::dlqr(sys.A, sys.B, Q, R) : ipend::lqr(sys.A, sys.B, Q, R);
  if (dt > 0) j["dt"] = dt;
  j["q_diag"] = vec(qd);
  j["r"] = r;
  j["K"] = mat(l.K);
  j["closed_loop_eigenvalues"] = complex_list(l.closed_loop_eigenvalues);
  j["riccati_residual"] = l.residual;
  std::cout << ipend::cli::json_text(j, o.point.pretty) << "\n";
}

const ipend::cli::Registration lqr_reg{
    {"lqr", "Print an LQR gain K (u = u* - K (z - z*)) and the closed-loop eigenvalues, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<LqrOptions>();
       app.footer(
           "Minimizes the integral of (z - z*)' Q (z - z*) + r (u - u*)^2 on the linearization "
           "at --at (with --sample-time: the sum over samples of the zero-order-hold "
           "discretization, "
           "dlqr). Q = diag(--q-diag), default all 1; r default 1. Prints one JSON object "
           "{\"equilibrium\", \"q\", \"v\", \"u\", \"input\", [\"dt\"], \"q_diag\", \"r\", \"K\": "
           "[[...]], \"closed_loop_eigenvalues\": [[re, im], ...], \"riccati_residual\"} on one "
           "line. The operating point must be an equilibrium (zdot = 0), else exit 2. A design "
           "that does not exist (e.g. the cart position not weighted: its mode "
           "lambda = 0 is then undetectable) is an error.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend lqr examples/models/single.json --at upright --q-diag 10,100,1,1 --r "
           "0.1");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       add_point_options(app, o->point);
       o->q_opt = app.add_option("--q-diag", o->q_diag,
                                 "state weights, 2n + 2 comma-separated numbers >= 0 (x, angles, "
                                 "xdot, angle rates); default all 1");
       app.add_option("--r", o->r, "input weight r > 0, default 1");
       return [o]() { run_lqr(*o); };
     }}};

struct PlaceOptions {
  std::string model, poles;
  Point point;
};

void run_place(const PlaceOptions& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  const OperatingPoint op = operating_point(model, o.point);
  const Eigen::VectorXcd poles = ipend::parse_complex_list<UsageError>("--poles", o.poles);
  const double dt = o.point.dt_opt->count() ? sample_time(o.point) : 0.0;
  require_equilibrium(model, op, "a state feedback about it cannot hold the state there");
  const ipend::DiscreteSystem<double> sys = design_system(model, op, dt);
  ipend::Placement<double> p;
  try {
    p = ipend::place(sys.A, sys.B, poles);
  } catch (const ipend::InvalidArgument& e) {
    throw design_error(e);
  }
  Json j = point_json(op, model);
  if (dt > 0) j["dt"] = dt;
  j["poles"] = complex_list(poles);
  j["K"] = mat(p.K);
  j["closed_loop_eigenvalues"] = complex_list(p.closed_loop_eigenvalues);
  j["placement_error"] = p.placement_error;
  std::cout << ipend::cli::json_text(j, o.point.pretty) << "\n";
}

const ipend::cli::Registration place_reg{
    {"place",
     "Print the state-feedback gain K (u = u* - K (z - z*)) that places the closed-loop "
     "eigenvalues, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<PlaceOptions>();
       app.footer(
           "Places the eigenvalues of A - B K at --poles for the linearization at --at (with "
           "--sample-time: z-plane poles of the zero-order-hold discretization). One input, "
           "2n + 2 poles; complex ones with their conjugates, written like -1+2i. Prints one "
           "JSON object {\"equilibrium\", \"q\", \"v\", \"u\", \"input\", [\"dt\"], "
           "\"poles\", \"K\": [[...]], \"closed_loop_eigenvalues\": [[re, im], ...], "
           "\"placement_error\"} on one line. Method: docs/CONTROL.md. An uncontrollable "
           "operating point, or poles the arithmetic cannot place (too close together for the "
           "system), is an error.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend place examples/models/single.json --at upright --poles "
           "-2,-3,-1+2i,-1-2i");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       add_point_options(app, o->point);
       app.add_option("--poles", o->poles,
                      "closed-loop eigenvalues, 2n + 2 comma-separated numbers, complex as "
                      "a+bi with their conjugates (z-plane with --sample-time)")
           ->required();
       return [o]() { run_place(*o); };
     }}};

struct KalmanOptions {
  std::string model, measure, process_noise, measurement_noise;
  Point point;
};

void run_kalman(const KalmanOptions& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  const int nz = 2 * model.nv();
  const OperatingPoint op = operating_point(model, o.point);
  const std::vector<std::string> names = ipend::state_names(model.links());
  std::vector<int> measured;
  try {
    measured = ipend::state_indices(model.links(), o.measure, "--measure");
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(e.what());
  }
  const Eigen::VectorXd q = ipend::cli::variances("--process-noise", o.process_noise, nz,
                                                   "one variance per state entry x, theta.., xdot, ..", false);
  const Eigen::VectorXd r =
      ipend::cli::variances("--measurement-noise", o.measurement_noise, static_cast<Eigen::Index>(measured.size()),
                            "one variance per --measure name", true);
  const double dt = o.point.dt_opt->count() ? sample_time(o.point) : 0.0;
  require_equilibrium(model, op, "a steady-state filter about it does not describe the motion");
  const ipend::DiscreteSystem<double> sys = design_system(model, op, dt);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(measured.size()), nz);
  for (std::size_t i = 0; i < measured.size(); ++i) C(static_cast<Eigen::Index>(i), measured[i]) = 1.0;
  const Eigen::MatrixXd Q = q.asDiagonal(), R = r.asDiagonal();
  ipend::Kalman<double> k;
  try {
    k = dt > 0 ? ipend::dlqe(sys.A, C, Q, R) : ipend::lqe(sys.A, C, Q, R);
  } catch (const ipend::InvalidArgument& e) {
    throw design_error(e);
  }
  Json j = point_json(op, model);
  if (dt > 0) j["dt"] = dt;
  Json m = Json::array();
  for (int i : measured) m.push_back(names[static_cast<std::size_t>(i)]);
  j["measure"] = m;
  j["process_noise"] = vec(q);
  j["measurement_noise"] = vec(r);
  j["L"] = mat(k.gain);
  j["P"] = mat(k.P);
  if (dt > 0) j["Z"] = mat(k.Z);
  j["estimator_eigenvalues"] = complex_list(k.estimator_eigenvalues);
  j["riccati_residual"] = k.residual;
  std::cout << ipend::cli::json_text(j, o.point.pretty) << "\n";
}

const ipend::cli::Registration kalman_reg{
    {"kalman", "Print a steady-state Kalman filter gain L and its covariance, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<KalmanOptions>();
       app.footer(
           "For the linearization at --at with process noise of variances --process-noise on "
           "every state (G = I) and measurements of the states --measure with variances "
           "--measurement-noise: continuous, the Kalman-Bucy gain L = P C' R^-1 (Octave's "
           "lqe); with --sample-time, the zero-order-hold discretization's measurement-update "
           "gain L = M = P C' (C P C' + R)^-1 of the predicted covariance P, and the updated "
           "covariance Z (Octave's dlqe). Prints one JSON object {\"equilibrium\", \"q\", \"v\", "
           "\"u\", \"input\", [\"dt\"], \"measure\", \"process_noise\", "
           "\"measurement_noise\", \"L\": [[... 2n + 2 rows x m ...]], \"P\", [\"Z\"], "
           "\"estimator_eigenvalues\", \"riccati_residual\"} on one line. Conventions: "
           "docs/CONTROL.md. Outputs that leave an unstable mode unseen (not detectable) are an "
           "error.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend kalman examples/models/single.json --at upright --measure x,theta1 "
           "--process-noise 0,0,1e-4,1e-2 --measurement-noise 1e-8,1e-6");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       add_point_options(app, o->point);
       app.add_option("--measure", o->measure,
                      "measured states, comma-separated names: x, theta1..thetaN, x_dot, "
                      "theta1_dot..")
           ->required();
       app.add_option("--process-noise", o->process_noise,
                      "process-noise variances, 2n + 2 numbers >= 0 (x, angles, xdot, rates)")
           ->required();
       app.add_option("--measurement-noise", o->measurement_noise,
                      "measurement-noise variances, one > 0 per --measure name")
           ->required();
       return [o]() { run_kalman(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_control
