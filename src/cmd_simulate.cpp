// SPDX-License-Identifier: MIT
// `ipend simulate MODEL.json --t-end T …`: integrates a model file under a simple open-loop
// input and writes the samples as CSV (docs/SIMULATION.md).
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <ipend/json.hpp>
#include <ipend/linearize.hpp>
#include <ipend/simulate.hpp>
#include <ipend/trajectory.hpp>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"

namespace {

using ipend::cli::UsageError;

struct Options {
  std::string model;
  double t_end = 0.0, dt = 0.01;
  std::vector<double> q0, v0, pulse, step, sine;
  std::string stepper = "dopri5";
  double rtol = 1e-8, atol = 1e-10, h = 1e-3, rail = 0.0;
  std::string out;
  bool quiet = false, report = false;
  // Closed loop (docs/SWINGUP.md): a plan, an LQR about an equilibrium, or a recorded input.
  std::string controller, u_table, at = "upright", q_diag;
  bool lqr = false;
  double u_max = std::numeric_limits<double>::infinity(), sample_time = 0.01, r = 1.0;
  CLI::Option *t_end_opt = nullptr, *q0_opt = nullptr, *v0_opt = nullptr, *q_diag_opt = nullptr,
              *dt_opt = nullptr, *u_max_opt = nullptr, *at_opt = nullptr, *r_opt = nullptr,
              *sample_time_opt = nullptr, *rail_opt = nullptr;
};

/// The inputs as given; the library names a bad value ("pulse.t_end: …").
ipend::InputSignal make_input_signal(const Options& o) {
  std::vector<ipend::InputSignal> parts;
  if (!o.pulse.empty())
    parts.push_back(ipend::InputSignal::pulse(o.pulse[0], o.pulse[1], o.pulse[2]));
  if (!o.step.empty()) parts.push_back(ipend::InputSignal::step(o.step[0], o.step[1]));
  if (!o.sine.empty()) parts.push_back(ipend::InputSignal::sine(o.sine[0], o.sine[1]));
  if (parts.empty()) return ipend::InputSignal::zero();
  if (parts.size() == 1) return parts[0];
  std::vector<double> breakpoints;
  for (const ipend::InputSignal& p : parts)
    breakpoints.insert(breakpoints.end(), p.breakpoints().begin(), p.breakpoints().end());
  return ipend::InputSignal(
      [parts](double t, const ipend::StateRef& z) {
        double u = 0.0;
        for (const ipend::InputSignal& p : parts) u += p(t, z);
        return u;
      },
      breakpoints);
}

/// The sum of the inputs given on the command line (none: u = 0).
ipend::InputSignal make_input(const Options& o) {
  try {
    return make_input_signal(o);
  } catch (const ipend::InvalidArgument& e) {
    // "pulse.t_end: must be > t_start …" → "--pulse t_end: …"
    std::string what = e.what();
    const std::size_t dot = what.find('.');
    if (dot != std::string::npos) what[dot] = ' ';
    throw ipend::cli::UsageError("--" + what);
  }
}

/// Initial coordinates from --q0/--v0: all n + 1 values, or 0 when the option is absent.
Eigen::VectorXd initial(const std::vector<double>& values, int nv, const char* option) {
  if (values.empty()) return Eigen::VectorXd::Zero(nv);
  if (static_cast<int>(values.size()) != nv)
    throw ipend::cli::UsageError(std::string(option) + ": expected " + std::to_string(nv) +
                                 " values (x and one angle per link), got " +
                                 std::to_string(values.size()));
  return Eigen::Map<const Eigen::VectorXd>(values.data(), nv);
}

/// Progress on stderr: a bar redrawn in place on a terminal, else a line every 5 s of wall time.
class Progress {
 public:
  Progress(double t0, double t_end, bool enabled)
      : t0_(t0),
        t_end_(t_end),
        enabled_(enabled),
        tty_(isatty(fileno(stderr)) != 0),
        start_(std::chrono::steady_clock::now()),
        last_(start_) {}

  void operator()(double t) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 1.0 || since < (tty_ ? 0.2 : 5.0)) return;
    last_ = now;
    const double f = std::min(1.0, (t - t0_) / (t_end_ - t0_));
    if (tty_) {
      const int width = 30, done = static_cast<int>(f * width);
      std::fprintf(stderr, "\r[%s%s] %5.1f%%  t = %.3f s", std::string(done, '#').c_str(),
                   std::string(width - done, '.').c_str(), 100 * f, t);
      drawn_ = true;
    } else {
      std::fprintf(stderr, "ipend simulate: t = %.3f s of %.3f s (%.0f%%), %.0f s elapsed\n", t,
                   t_end_, 100 * f, elapsed);
    }
  }
  void finish() {
    if (drawn_) std::fputc('\n', stderr);
  }
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double t0_, t_end_;
  bool enabled_, tty_, drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

/// The (t, u) columns of a recorded-input CSV: a header naming `t` and `u` (or, for force-input
/// models, `force`: a simulate CSV), then one row of numbers per sample.
void read_input_table(const std::string& path, bool force_input, std::vector<double>& times,
                      std::vector<double>& values) {
  std::ifstream in(path);
  if (!in) throw UsageError("--u-table: " + path + ": cannot open: " + std::strerror(errno));
  std::string line;
  if (!std::getline(in, line)) throw UsageError("--u-table: " + path + ": empty file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = ipend::detail::csv_cells(line);
  long t_col = -1, u_col = -1, force_col = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "t") t_col = static_cast<long>(i);
    if (header[i] == "u") u_col = static_cast<long>(i);
    if (header[i] == "force") force_col = static_cast<long>(i);
  }
  if (u_col < 0 && force_col >= 0 && !force_input)
    throw UsageError("--u-table: " + path +
                     ": has a 'force' column but no 'u'; this model's input is the cart "
                     "acceleration, not the force");
  if (u_col < 0) u_col = force_col;
  if (t_col < 0 || u_col < 0)
    throw UsageError("--u-table: " + path +
                     ": the header needs a 't' and a 'u' (or 'force') column");
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = ipend::detail::csv_cells(line);
    if (cells.size() != header.size())
      throw UsageError("--u-table: " + path + ": line " + std::to_string(number) + ": expected " +
                       std::to_string(header.size()) + " values, got " +
                       std::to_string(cells.size()));
    for (long c : {t_col, u_col}) {
      const std::string& text = cells[static_cast<std::size_t>(c)];
      double x = 0.0;
      if (!ipend::detail::parse_finite(text, x))
        throw UsageError("--u-table: " + path + ": line " + std::to_string(number) + ": column " +
                         header[static_cast<std::size_t>(c)] + ": '" + text +
                         "' is not a finite number");
      (c == t_col ? times : values).push_back(x);
    }
  }
  if (times.empty()) throw UsageError("--u-table: " + path + ": no rows");
}

/// The plan of --controller for this model.
ipend::Plan load_plan(const std::string& path, const ipend::Model<double>& model, double u_max) {
  std::ifstream in(path);
  if (!in) throw UsageError("--controller: " + path + ": cannot open: " + std::strerror(errno));
  try {
    return ipend::read_plan(in, model.links(), u_max, path);
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--controller: ") + e.what());
  }
}

/// --lqr: the discrete LQR about the equilibrium --at for the zero-order hold at --sample-time,
/// as a one-row plan (u = clamp(u* − K (z − z*), ±u_max), angle errors wrapped).
ipend::Plan lqr_plan(const ipend::Model<double>& model, const Options& o) {
  const int nz = 2 * model.nv();
  Eigen::VectorXd target = Eigen::VectorXd::Zero(nz);
  try {
    target.head(model.nv()) =
        ipend::equilibrium_state(model, ipend::parse_equilibrium_name(o.at, model.links(), "--at"));
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(e.what());
  }
  Eigen::VectorXd w = Eigen::VectorXd::Ones(nz);
  if (o.q_diag_opt->count()) {
    std::vector<double> values;
    std::stringstream ss(o.q_diag);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      std::size_t used = 0;
      double x = std::numeric_limits<double>::quiet_NaN();
      try {
        x = std::stod(cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cell.size() || !(x >= 0) || !std::isfinite(x))
        throw UsageError("--q-diag: '" + cell + "' is not a number >= 0");
      values.push_back(x);
    }
    if (static_cast<int>(values.size()) != nz)
      throw UsageError("--q-diag: expected " + std::to_string(nz) + " weights, got " +
                       std::to_string(values.size()));
    w = Eigen::Map<const Eigen::VectorXd>(values.data(), nz);
  }
  if (!(o.r > 0) || !std::isfinite(o.r))
    throw UsageError("--r: must be > 0, got " + ipend::format_number(o.r));
  if (!(o.sample_time > 0) || !std::isfinite(o.sample_time))
    throw UsageError("--sample-time: must be > 0, got " + ipend::format_number(o.sample_time));
  const ipend::Linearization<double> lin = ipend::linearize(model, target.head(model.nv()));
  const ipend::DiscreteSystem<double> d = ipend::c2d(lin, o.sample_time);
  ipend::Lqr<double> l;
  try {
    l = ipend::dlqr(d.A, d.B, Eigen::MatrixXd(w.asDiagonal()),
                    Eigen::MatrixXd::Constant(1, 1, o.r));
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--lqr: ") + e.what());
  }
  ipend::Plan plan;
  plan.dt = o.sample_time;
  plan.u_max = o.u_max;
  plan.links = model.links();
  plan.maneuver_rows = 1;
  plan.z = target;
  plan.u = Eigen::VectorXd::Zero(1);
  plan.K = l.K;
  return plan;
}

void run(const Options& o) {
  const ipend::Description d = ipend::load_model(o.model);
  const ipend::Model<double> model(d);
  if (!o.out.empty()) ipend::cli::refuse_overwrite("-o", o.out, {o.model, o.controller, o.u_table});
  const int modes = (o.controller.empty() ? 0 : 1) + (o.lqr ? 1 : 0) + (o.u_table.empty() ? 0 : 1);
  if (modes > 1) throw UsageError("--controller, --lqr and --u-table exclude each other: give one");
  if (modes == 1 && (!o.pulse.empty() || !o.step.empty() || !o.sine.empty()))
    throw UsageError(std::string(o.lqr                  ? "--lqr"
                                 : o.controller.empty() ? "--u-table"
                                                        : "--controller") +
                     " cannot be combined with --pulse, --step or --sine");
  if (!(o.u_max > 0))
    throw UsageError("--u-max: must be > 0, got " + ipend::format_number(o.u_max));
  if (o.u_max_opt->count() && o.controller.empty() && !o.lqr)
    throw UsageError("--u-max bounds a controller's input: give it with --controller or --lqr");
  if (!o.controller.empty() && !o.u_max_opt->count())
    throw UsageError(
        "--controller needs --u-max, the plan's input bound (U of `ipend swingup`; "
        "the plan file does not hold it)");
  for (const CLI::Option* lqr_only : {o.at_opt, o.q_diag_opt, o.r_opt, o.sample_time_opt})
    if (lqr_only->count() && !o.lqr)
      throw UsageError(lqr_only->get_name() + " sets up the LQR: give it with --lqr");
  std::unique_ptr<ipend::Plan> plan;
  if (!o.controller.empty())
    plan = std::make_unique<ipend::Plan>(load_plan(o.controller, model, o.u_max));
  if (o.lqr) plan = std::make_unique<ipend::Plan>(lqr_plan(model, o));
  const bool from_plan = plan && !o.controller.empty();
  if (!o.t_end_opt->count() && !from_plan)
    throw UsageError("--t-end is required (except with --controller: then the plan's end)");
  Eigen::VectorXd q0 = initial(o.q0, model.nv(), "--q0"), v0 = initial(o.v0, model.nv(), "--v0");
  if (from_plan) {  // start where the plan starts unless told otherwise
    if (!o.q0_opt->count()) q0 = plan->z.col(0).head(model.nv());
    if (!o.v0_opt->count()) v0 = plan->z.col(0).tail(model.nv());
  }
  const Eigen::VectorXd z0 = ipend::state(q0, v0);
  ipend::SimulationOptions so;
  so.t0 = from_plan ? plan->t0 : 0.0;
  so.t_end = o.t_end_opt->count() ? o.t_end : plan->time(plan->rows() - 1) + plan->dt;
  so.dt = o.dt;
  if (plan) {
    // Output on the controller's grid: every sample, or an interval that divides it.
    if (!o.dt_opt->count()) so.dt = plan->dt;
    const double ratio = plan->dt / so.dt;
    if (!(so.dt > 0) || !(std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio) || ratio < 0.5)
      throw UsageError("--dt: must divide the controller's sample time " +
                       ipend::format_number(plan->dt) +
                       " (an output interval of it or a "
                       "whole fraction), got " +
                       ipend::format_number(o.dt));
  }
  so.stepper = ipend::parse_stepper(o.stepper, "--stepper");
  so.rtol = o.rtol;
  so.atol = o.atol;
  so.step = o.h;
  if (o.rail_opt->count() ? !(o.rail > 0.0) || !std::isfinite(o.rail) : false)
    throw ipend::cli::UsageError("--rail: must be > 0, got " + ipend::format_number(o.rail));
  if (o.rail > 0.0) {
    const double rail = o.rail;
    so.stop = [rail](double, const ipend::StateRef& z) { return std::abs(z(0)) > rail; };
  }
  try {
    ipend::detail::check_options(so);
  } catch (const ipend::InvalidArgument& e) {
    // Name the command-line option, not the library's field.
    const std::string what = e.what();
    const std::size_t colon = what.find(':');
    const std::string field = what.substr(0, colon);
    const std::string option = field == "t_end"  ? "--t-end"
                               : field == "step" ? "--h"
                                                 : "--" + field;
    throw ipend::cli::UsageError(option + what.substr(colon));
  }
  ipend::InputSignal input = make_input(o);
  if (!o.u_table.empty()) {
    std::vector<double> times, values;
    read_input_table(o.u_table, model.input() == ipend::Input::force, times, values);
    try {
      input = ipend::InputSignal::held(std::move(times), std::move(values));
    } catch (const ipend::InvalidArgument& e) {
      throw UsageError("--u-table: " + o.u_table + ": " + e.what());
    }
  }

  Progress progress(so.t0, so.t_end, !o.quiet);
  so.on_step = [&progress](double t) { progress(t); };
  double e0 = 0.0, drift = 0.0, peak_u = 0.0, peak_x = 0.0;
  std::size_t k = 0;
  ipend::SimulationResult r;
  // To a temporary file renamed on success: a run that fails leaves no CSV (nor a partial one).
  const auto write = [&](std::ostream& out) {
    const ipend::CsvWriter csv(out, model.links());
    const std::function<void(const ipend::Sample&)> observer = [&](const ipend::Sample& s) {
      csv(s);
      const double e = s.kinetic + s.potential;
      if (k++ == 0) e0 = e;
      drift = std::max(drift, std::abs(e - e0));
      peak_x = std::max(peak_x, std::abs(s.z(0)));
      if (!plan) peak_u = std::max(peak_u, std::abs(input(s.t, s.z)));
    };
    if (plan) {
      const ipend::Plan& pl = *plan;
      r = ipend::simulate_sampled(
          model, z0,
          [&](double t, const ipend::StateRef& z) {
            const double u = pl.control(t, z);
            peak_u = std::max(peak_u, std::abs(u));
            return u;
          },
          pl.dt, so, observer);
    } else {
      r = ipend::simulate(model, z0, input, so, observer);
    }
    progress.finish();
  };
  if (o.out.empty()) {
    write(std::cout);
    std::cout.flush();
    if (!std::cout) throw std::runtime_error("writing the CSV to standard output failed");
  } else {
    ipend::cli::write_file_atomically("-o", o.out, {o.model, o.controller, o.u_table}, write);
  }
  if (r.stopped && !o.quiet)
    std::fprintf(stderr, "ipend simulate: stopped at t = %g s: |x| > %g m (--rail)\n", r.t_final,
                 o.rail);
  if (modes == 1 && !o.quiet) {
    std::string target;
    if (plan) {
      const double err = ipend::detail::wrapped_error_norm(
          r.z_final, plan->z.col(plan->row_at(r.t_final)), model.links());
      target = ", final-state error " + ipend::format_number(err) +
               " (max over x, angles wrapped, rates)";
    }
    std::fprintf(stderr, "ipend simulate: %s t = %g s: peak |u| %.6g, peak |x| %.6g m%s\n",
                 o.lqr                  ? "LQR"
                 : o.controller.empty() ? "recorded input"
                                        : "plan",
                 r.t_final, peak_u, peak_x, target.c_str());
  }
  if (o.report)
    std::fprintf(stderr,
                 "ipend simulate: %zu samples, %zu steps, %zu evaluations, %.3f s wall time; "
                 "max |E - E0| = %.3g J (%.3g of |E0|)\n",
                 r.samples, r.steps, r.evaluations, progress.elapsed(), drift,
                 e0 != 0.0 ? drift / std::abs(e0) : 0.0);
}

const ipend::cli::Registration registration{
    {"simulate",
     "Integrate a model file (open loop, a swing-up plan or LQR) and write t, q, v, force, "
     "energies as CSV",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.add_option("model", o->model, "model file (JSON, docs/MODEL.md section 7)")->required();
       o->t_end_opt = app.add_option("--t-end", o->t_end,
                                     "horizon [s] (with --controller: default the plan's end)");
       o->dt_opt = app.add_option("--dt", o->dt,
                                  "output sample interval [s] (default 0.01; closed loop: the "
                                  "controller's sample time)");
       o->q0_opt =
           app.add_option("--q0", o->q0, "initial x, theta1..thetaN (model's frame; default 0)")
               ->delimiter(',');
       o->v0_opt =
           app.add_option("--v0", o->v0, "initial x_dot, theta1_dot..thetaN_dot (default 0)")
               ->delimiter(',');
       app.add_option("--pulse", o->pulse, "force pulse A,t_start,t_end: F = A on [t_start, t_end)")
           ->delimiter(',')
           ->expected(3)
           ->allow_extra_args(false);
       app.add_option("--step", o->step, "force step A,t0: F = A from t0 on")
           ->delimiter(',')
           ->expected(2)
           ->allow_extra_args(false);
       app.add_option("--sine", o->sine, "sine force A,freq_hz: F = A sin(2 pi f t)")
           ->delimiter(',')
           ->expected(2)
           ->allow_extra_args(false);
       app.add_option("--stepper", o->stepper, "dopri5 (default), rk4 or bulirsch_stoer");
       app.add_option("--rtol", o->rtol, "relative tolerance, adaptive steppers (default 1e-8)");
       app.add_option("--atol", o->atol, "absolute tolerance, adaptive steppers (default 1e-10)");
       app.add_option("--h", o->h, "rk4 step [s] (default 1e-3)");
       o->rail_opt = app.add_option("--rail", o->rail, "stop once |x| exceeds this [m], > 0");
       app.add_option("-o,--output", o->out, "CSV file (default: standard output)");
       app.add_flag("-q,--quiet", o->quiet, "no progress on stderr");
       app.add_flag("--report", o->report, "print steps, wall time and energy drift on stderr");
       app.add_option("--controller", o->controller,
                      "closed loop: replay a plan CSV of `ipend swingup` (u = clamp(u* - K (z - "
                      "z*), +-u_max) held over each of its samples); starts at its first state");
       app.add_flag("--lqr", o->lqr,
                    "closed loop: discrete LQR about --at for a zero-order hold at --sample-time");
       app.add_option("--u-table", o->u_table,
                      "open loop: replay a recorded input, a CSV with columns t and u (or force), "
                      "each value held until the next time");
       o->u_max_opt = app.add_option(
           "--u-max", o->u_max, "input bound of --controller (required) and --lqr (default none)");
       o->at_opt =
           app.add_option("--at", o->at, "--lqr: equilibrium (upright, downward, up-down, ...)");
       o->q_diag_opt = app.add_option("--q-diag", o->q_diag,
                                      "--lqr: state weights, 2n + 2 numbers >= 0 (default all 1)");
       o->r_opt = app.add_option("--r", o->r, "--lqr: input weight > 0 (default 1)");
       o->sample_time_opt = app.add_option("--sample-time", o->sample_time,
                                           "--lqr: controller sample time [s] (default 0.01)");
       return [o]() { run(*o); };
     }}};

}  // namespace
