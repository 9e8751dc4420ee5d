// SPDX-License-Identifier: MIT
// `ipend swingup MODEL.json --t-final T --dt DT --u-max U --x-max X -o plan.csv`: a swing-up
// plan (nominal trajectory, TVLQR gains, LQR hold) as CSV (docs/SWINGUP.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <ipend/io/json.hpp>
#include <ipend/control/trajectory_optimization.hpp>
#include <ipend/io/plan_csv.hpp>
#include <memory>
#include <string>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_swingup {
namespace {

using ipend::cli::UsageError;

struct Options {
  std::string model, from = "downward", to = "upright", out;
  double t_final = 0.0, dt = 0.01, u_max = 0.0, x_max = 0.0, hold = 5.0, margin = 0.1;
  int max_iterations = 2000, threads = 0;
  bool quiet = false, single_start = false;
};

Eigen::VectorXd rest_state(const ipend::Model<double>& model, const std::string& name,
                           const char* option) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
  try {
    z.head(model.nv()) =
        ipend::equilibrium_state(model, ipend::parse_equilibrium_name(name, model.links(), option));
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(e.what());
  }
  return z;
}

void run(const Options& o) {
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  ipend::TrajectoryProblem p;
  p.z_initial = rest_state(model, o.from, "--from");
  p.z_target = rest_state(model, o.to, "--to");
  p.t_final = o.t_final;
  p.dt = o.dt;
  p.u_max = o.u_max;
  p.x_max = o.x_max;
  ipend::TrajectoryOptions opt;
  opt.margin = o.margin;
  opt.max_iterations = o.max_iterations;
  opt.multi_start = !o.single_start;
  opt.threads = o.threads;
  if (!o.out.empty()) ipend::cli::check_output("-o", o.out, {o.model});
  const auto start = std::chrono::steady_clock::now();
  ipend::Plan plan;
  try {
    plan = ipend::plan_trajectory(model, p, opt, o.hold);
  } catch (const ipend::InvalidArgument& e) {
    // "t_final: …" → "--t-final: …"
    std::string what = e.what();
    const std::string field = what.substr(0, what.find(':'));
    const char* option = field == "t_final"          ? "--t-final"
                         : field == "u_max"          ? "--u-max"
                         : field == "x_max"          ? "--x-max"
                         : field == "dt"             ? "--sample-time"
                         : field == "hold"           ? "--hold"
                         : field == "margin"         ? "--margin"
                         : field == "z_target[0]"    ? "--to"
                         : field == "max_iterations" ? "--max-iterations"
                         : field == "threads"        ? "--threads"
                                                     : nullptr;
    if (option) what = option + what.substr(field.size());
    throw UsageError(what);
  } catch (const ipend::TrajectoryError& e) {
    throw std::runtime_error(std::string("swingup: ") + e.what());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.out.empty()) {
    ipend::write_plan(std::cout, plan);
  } else {
    ipend::cli::write_file_atomically("-o", o.out, {o.model},
                                      [&](std::ostream& out) { ipend::write_plan(out, plan); });
  }
  if (!o.quiet) {
    const ipend::TrajectoryResult& r = plan.optimization;
    std::fprintf(stderr,
                 "ipend swingup: converged in %d iterations (%d multiplier updates), %.3f s: cost "
                 "%.6g, final-state error %.3g, track violation %.3g m, max |u| %.6g, max |x| "
                 "%.6g m; %ld rows (%d maneuver + %ld hold)%s%s\n",
                 r.iterations, r.outer_iterations, seconds, r.cost, r.final_state_error,
                 r.constraint_violation, r.u.cwiseAbs().maxCoeff(),
                 r.z.row(0).cwiseAbs().maxCoeff(), static_cast<long>(plan.rows()),
                 plan.maneuver_rows, static_cast<long>(plan.rows() - plan.maneuver_rows),
                 o.out.empty() ? "" : " in ", o.out.c_str());
    // Every start of the multi-start; the plan is the least-effort converged one.
    for (std::size_t i = 0; i < plan.starts.size(); ++i) {
      const ipend::StartReport& st = plan.starts[i];
      const bool chosen = static_cast<int>(i) == plan.winning_start;
      std::fprintf(stderr,
                   "ipend swingup: start %zu (%s): %s, J %.6g, %d iterations, final-state error "
                   "%.3g%s\n",
                   i + 1, st.name.c_str(),
                   st.converged ? "converged" : st.over_budget ? "over its budget" : "not converged",
                   st.cost, st.iterations, st.final_state_error, chosen ? " (the plan)" : "");
    }
  }
}

const ipend::cli::Registration registration{
    {"swingup",
     "Plan a swing-up (or any rest-to-rest move) under force and track limits: CSV of z*, u*, K",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Optimizes the inputs u_0..u_{N-1} (N = T/dt, held over each dt) on the RK4 step of the "
           "model so that the motion goes from --from to --to at rest in T seconds with |u| <= "
           "(1 - margin) U and |x| <= (1 - margin) X, minimizing the input effort "
           "(control-limited iLQR in an augmented Lagrangian, from several starting guesses on "
           "every core; the least-effort converged motion wins, the same whatever --threads), "
           "then adds time-varying LQR gains "
           "and --hold seconds of LQR at the target. The CSV has the columns "
           "t,x,theta1..thetaN,x_dot,theta1_dot..thetaN_dot,u,k0..k{2N+1}: the controller is u = "
           "clamp(u* - sum_j k_j (z_j - z*_j), +-U) on [t, t + dt), angle errors wrapped into "
           "(-pi, pi]. Replay it with `ipend simulate MODEL --controller plan.csv --u-max U`. "
           "When no motion is found: one line with the best final-state error, exit code 2, "
           "no file.\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend swingup examples/models/quanser_ip02.json --t-final 3 --sample-time "
           "0.02 "
           "--u-max 8.6 --x-max 0.35 -o plan.csv");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       ipend::cli::real(app.add_option("--t-final", o->t_final,
                                       "maneuver time T [s], a whole number of --sample-time"))
           ->required();
       ipend::cli::real(app.add_option(
           "--sample-time,--dt", o->dt,
           "zero-order-hold sample time of the plan [s] (default 0.01; --dt is an alias)"));
       ipend::cli::real(
           app.add_option("--u-max", o->u_max,
                          "input bound U > 0: cart force [N] (acceleration [m/s^2] for \"input\": "
                          "\"acceleration\" models)"))
           ->required();
       ipend::cli::real(
           app.add_option("--x-max", o->x_max, "track half-length X > 0 [m]: |x| <= X"))
           ->required();
       ipend::cli::real(app.add_option("--hold", o->hold,
                                       "seconds of LQR hold at the target after T (default 5)"));
       app.add_option("--from", o->from,
                      "initial rest state: downward (default), upright, up-down, ...");
       app.add_option("--to", o->to, "final rest state: upright (default), downward, down-up, ...");
       ipend::cli::real(
           app.add_option("--margin", o->margin,
                          "fraction of U and X kept for the feedback, in [0, 1) (default 0.1)"));
       ipend::cli::whole(
           app.add_option("--max-iterations", o->max_iterations, "iLQR iterations (default 2000)"));
       app.add_flag("--single-start", o->single_start,
                    "one iLQR run from u = 0 instead of the multi-start (docs/SWINGUP.md)");
       ipend::cli::whole(app.add_option(
           "--threads", o->threads, "threads of the multi-start's starts (default 0: every core)"));
       app.add_option("-o,--output", o->out, "CSV file (default: standard output)");
       app.add_flag("-q,--quiet", o->quiet, "no report on stderr (the summary and one line per start)");
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_swingup
