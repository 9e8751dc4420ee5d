// SPDX-License-Identifier: MIT
// `ipend simulate MODEL.json --t-end T …`: integrates a model file under a simple open-loop
// input and writes the samples as CSV (docs/SIMULATION.md).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <ipend/json.hpp>
#include <ipend/simulate.hpp>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"

namespace {

struct Options {
  std::string model;
  double t_end = 0.0, dt = 0.01;
  std::vector<double> q0, v0, pulse, step, sine;
  std::string stepper = "dopri5";
  double rtol = 1e-8, atol = 1e-10, h = 1e-3, rail = 0.0;
  std::string out;
  bool quiet = false, report = false;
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

void run(const Options& o) {
  const ipend::Description d = ipend::load_model(o.model);
  const ipend::Model<double> model(d);
  const Eigen::VectorXd z0 =
      ipend::state(initial(o.q0, model.nv(), "--q0"), initial(o.v0, model.nv(), "--v0"));
  ipend::SimulationOptions so;
  so.t_end = o.t_end;
  so.dt = o.dt;
  so.stepper = ipend::parse_stepper(o.stepper, "--stepper");
  so.rtol = o.rtol;
  so.atol = o.atol;
  so.step = o.h;
  if (o.rail < 0.0 || !std::isfinite(o.rail))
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
  const ipend::InputSignal input = make_input(o);

  std::ofstream file;
  if (!o.out.empty()) {
    file.open(o.out);
    if (!file) throw ipend::cli::UsageError("-o: cannot write " + o.out);
  }
  std::ostream& out = o.out.empty() ? std::cout : file;
  Progress progress(so.t0, so.t_end, !o.quiet);
  so.on_step = [&progress](double t) { progress(t); };
  const ipend::CsvWriter csv(out, model.links());
  double e0 = 0.0, drift = 0.0;
  std::size_t k = 0;
  const ipend::SimulationResult r =
      ipend::simulate(model, z0, input, so, [&](const ipend::Sample& s) {
        csv(s);
        const double e = s.kinetic + s.potential;
        if (k++ == 0) e0 = e;
        drift = std::max(drift, std::abs(e - e0));
      });
  progress.finish();
  out.flush();
  if (!out)
    throw std::runtime_error("writing the CSV failed" + (o.out.empty() ? "" : ": " + o.out));
  if (r.stopped && !o.quiet)
    std::fprintf(stderr, "ipend simulate: stopped at t = %g s: |x| > %g m (--rail)\n", r.t_final,
                 o.rail);
  if (o.report)
    std::fprintf(stderr,
                 "ipend simulate: %zu samples, %zu steps, %zu evaluations, %.3f s wall time; "
                 "max |E - E0| = %.3g J (%.3g of |E0|)\n",
                 r.samples, r.steps, r.evaluations, progress.elapsed(), drift,
                 e0 != 0.0 ? drift / std::abs(e0) : 0.0);
}

const ipend::cli::Registration registration{
    {"simulate",
     "Integrate a model file under an open-loop force and write t, q, v, force, energies as CSV",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.add_option("model", o->model, "model file (JSON, MODEL.md section 7)")->required();
       app.add_option("--t-end", o->t_end, "horizon [s]")->required();
       app.add_option("--dt", o->dt, "output sample interval [s] (default 0.01)");
       app.add_option("--q0", o->q0, "initial x, theta1..thetaN (model's frame; default 0)")
           ->delimiter(',');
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
       app.add_option("--rail", o->rail, "stop once |x| exceeds this [m]");
       app.add_option("-o,--output", o->out, "CSV file (default: standard output)");
       app.add_flag("-q,--quiet", o->quiet, "no progress on stderr");
       app.add_flag("--report", o->report, "print steps, wall time and energy drift on stderr");
       return [o]() { run(*o); };
     }}};

}  // namespace
