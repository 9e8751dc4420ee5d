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
#include <ipend/io/json.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/integration/simulate.hpp>
#include <ipend/control/kalman.hpp>
#include <ipend/control/lqg.hpp>
#include <ipend/control/lqr.hpp>
#include <ipend/control/plan.hpp>
#include <ipend/estimation/kalman_filter.hpp>
#include <ipend/estimation/output_feedback.hpp>
#include <ipend/estimation/sensor.hpp>
#include <ipend/io/controller_c.hpp>
#include <ipend/io/plan_csv.hpp>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_simulate {
namespace {

using ipend::cli::UsageError;

struct Options {
  std::string model;
  double t_end = 0.0, dt = 0.01;
  std::string q0, v0;
  std::vector<std::string> pulse, step, sine;
  std::string stepper = "dopri5";
  double rtol = 1e-8, atol = 1e-10, h = 1e-3, rail = 0.0;
  std::string out;
  bool quiet = false, report = false;
  // Closed loop (docs/SWINGUP.md): a plan, an LQR about an equilibrium, or a recorded input.
  std::string controller, u_table, at = "upright", q_diag;
  bool lqr = false;
  double u_max = std::numeric_limits<double>::infinity(), sample_time = 0.01, r = 1.0;
  // The rig (docs/ESTIMATION.md): sensors, an estimator, an input delay.
  std::string measure, sensor_noise, quantize, estimator, process_noise, measurement_noise;
  int seed = 1, delay = 0;
  CLI::Option *measure_opt = nullptr, *sensor_noise_opt = nullptr, *quantize_opt = nullptr,
              *seed_opt = nullptr, *estimator_opt = nullptr, *process_noise_opt = nullptr,
              *measurement_noise_opt = nullptr, *delay_opt = nullptr;
  CLI::Option *t_end_opt = nullptr, *q0_opt = nullptr, *v0_opt = nullptr, *q_diag_opt = nullptr,
              *dt_opt = nullptr, *u_max_opt = nullptr, *at_opt = nullptr, *r_opt = nullptr,
              *sample_time_opt = nullptr, *rail_opt = nullptr, *rtol_opt = nullptr,
              *atol_opt = nullptr, *h_opt = nullptr;
};

/// The numbers of one --pulse/--step/--sine: exactly `count` of them.
std::vector<double> input_numbers(const std::string& option, const std::string& text,
                                  std::size_t count, const char* what) {
  const Eigen::VectorXd v = ipend::cli::parse_number_list(option, text);
  if (static_cast<std::size_t>(v.size()) != count)
    throw UsageError(option + ": expected " + std::to_string(count) + " numbers (" + what +
                     "), got " + std::to_string(v.size()) + " in '" + text + "'");
  return std::vector<double>(v.data(), v.data() + v.size());
}

/// The inputs as given; the library names a bad value ("pulse.t_end: …").
ipend::InputSignal make_input_signal(const Options& o) {
  std::vector<ipend::InputSignal> parts;
  for (const std::string& text : o.pulse) {
    const std::vector<double> p = input_numbers("--pulse", text, 3, "A,t_start,t_end");
    parts.push_back(ipend::InputSignal::pulse(p[0], p[1], p[2]));
  }
  for (const std::string& text : o.step) {
    const std::vector<double> p = input_numbers("--step", text, 2, "A,t0");
    parts.push_back(ipend::InputSignal::step(p[0], p[1]));
  }
  for (const std::string& text : o.sine) {
    const std::vector<double> p = input_numbers("--sine", text, 2, "A,freq_hz");
    parts.push_back(ipend::InputSignal::sine(p[0], p[1]));
  }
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

/// One line on stderr for each input that starts at or after the run's end (it does nothing).
void warn_late_inputs(const Options& o, double t_end) {
  const auto late = [&](const char* option, const std::string& text, double start) {
    if (start >= t_end)
      std::fprintf(stderr,
                   "ipend simulate: warning: %s %s starts at t = %s s, not before the end of the "
                   "run (%s s): it has no effect\n",
                   option, text.c_str(), ipend::format_number(start).c_str(),
                   ipend::format_number(t_end).c_str());
  };
  for (const std::string& text : o.pulse)
    late("--pulse", text, input_numbers("--pulse", text, 3, "A,t_start,t_end")[1]);
  for (const std::string& text : o.step)
    late("--step", text, input_numbers("--step", text, 2, "A,t0")[1]);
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

/// The (t, u) columns of a recorded-input CSV (ipend/io/csv.hpp's dialect): a header naming `t` and
/// `u` (or, for force-input models, `force`: a simulate CSV), then one row of numbers per sample.
void read_input_table(const std::string& path, bool force_input, std::vector<double>& times,
                      std::vector<double>& values) {
  ipend::cli::TextStream in(ipend::cli::read_text(path, ipend::cli::FileKind::csv));
  const std::string source = ipend::cli::input_name(path);
  std::string line;
  long number = 0;
  if (!ipend::csv::next_line(in, line, number))
    throw UsageError("--u-table: " + source + ": empty file");
  const std::vector<std::string> header = ipend::csv::split(line);
  long t_col = -1, u_col = -1, force_col = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "t") t_col = static_cast<long>(i);
    if (header[i] == "u") u_col = static_cast<long>(i);
    if (header[i] == "force") force_col = static_cast<long>(i);
  }
  if (u_col < 0 && force_col >= 0 && !force_input)
    throw UsageError("--u-table: " + source +
                     ": has a 'force' column but no 'u'; this model's input is the cart "
                     "acceleration, not the force");
  if (u_col < 0) u_col = force_col;
  if (t_col < 0 || u_col < 0)
    throw UsageError("--u-table: " + source +
                     ": the header needs a 't' and a 'u' (or 'force') column");
  try {
    while (ipend::csv::next_line(in, line, number)) {
      if (ipend::csv::blank(line)) continue;
      const std::vector<std::string> cells = ipend::csv::split(line);
      ipend::csv::require_fields(source, number, cells, header.size());
      for (long c : {t_col, u_col}) {
        const auto column = static_cast<std::size_t>(c);
        (c == t_col ? times : values)
            .push_back(ipend::csv::number(source, number, header[column], cells[column]));
      }
    }
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--u-table: ") + e.what());
  }
  if (times.empty()) throw UsageError("--u-table: " + source + ": no rows");
}

/// The plan of --controller for this model.
ipend::Plan load_plan(const std::string& path, const ipend::Model<double>& model, double u_max) {
  ipend::cli::TextStream in(ipend::cli::read_text(path, ipend::cli::FileKind::csv));
  try {
    return ipend::read_plan(in, model.links(), u_max, ipend::cli::input_name(path));
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--controller: ") + e.what());
  }
}

/// The state z* = (q*, 0) of --at's equilibrium: --lqr's target and the kalman filter's point.
Eigen::VectorXd equilibrium_target(const ipend::Model<double>& model, const Options& o) {
  Eigen::VectorXd target = Eigen::VectorXd::Zero(2 * model.nv());
  try {
    target.head(model.nv()) =
        ipend::equilibrium_state(model, ipend::parse_equilibrium_name(o.at, model.links(), "--at"));
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(e.what());
  }
  return target;
}

/// --lqr: the discrete LQR about the equilibrium --at for the zero-order hold at --sample-time,
/// as a one-row plan (u = clamp(u* − K (z − z*), ±u_max), angle errors wrapped).
ipend::Plan lqr_plan(const ipend::Model<double>& model, const Options& o) {
  const int nz = 2 * model.nv();
  const Eigen::VectorXd target = equilibrium_target(model, o);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(nz);
  if (o.q_diag_opt->count()) {
    w = ipend::cli::parse_number_list("--q-diag", o.q_diag);
    ipend::cli::require_size("--q-diag", w, nz, "one weight >= 0 per state entry");
    for (Eigen::Index i = 0; i < nz; ++i)
      if (!(w(i) >= 0))
        throw UsageError("--q-diag: entry " + std::to_string(i) + " must be >= 0, got " +
                         ipend::format_number(w(i)));
  }
  if (!(o.r > 0) || !std::isfinite(o.r))
    throw UsageError("--r: must be > 0, got " + ipend::format_number(o.r));
  if (!(o.sample_time > 0) || !std::isfinite(o.sample_time))
    throw UsageError("--sample-time: must be > 0, got " + ipend::format_number(o.sample_time));
  const ipend::Linearization<double> lin = ipend::linearize(model, target.head(model.nv()));
  ipend::DiscreteSystem<double> d;
  try {
    d = ipend::c2d(lin, o.sample_time);
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::option_error(e, {{"dt", "--sample-time"}});
  }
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

/// The checks of the controller's options that simulate and export-controller share: --u-max
/// > 0 and only with a controller, --controller with its --u-max, the LQR's options only with
/// --lqr.
void check_controller_options(const Options& o) {
  if (!(o.u_max > 0))
    throw UsageError("--u-max: must be > 0, got " + ipend::format_number(o.u_max));
  if (o.u_max_opt->count() && o.controller.empty() && !o.lqr)
    throw UsageError("--u-max bounds a controller's input: give it with --controller or --lqr");
  if (!o.controller.empty() && !o.u_max_opt->count())
    throw UsageError(
        "--controller needs --u-max, the plan's input bound (U of `ipend swingup`; "
        "the plan file does not hold it)");
  for (const CLI::Option* lqr_only : {o.q_diag_opt, o.r_opt, o.sample_time_opt})
    if (lqr_only->count() && !o.lqr)
      throw UsageError(lqr_only->get_name() + " sets up the LQR: give it with --lqr");
}

/// The rig of the closed loop: the sensor, the estimator and the delay of the options (none of
/// them given: no rig, the controller reads the exact state).
struct Rig {
  std::unique_ptr<ipend::Sensor> sensor;
  std::unique_ptr<ipend::StateEstimator> estimator;
  int delay = 0;
  bool measured = false;  // --measure given: the CSV adds the y_ columns
  // For the C export: --estimator kalman's model and gain; the filters' Q, R and P0.
  Eigen::MatrixXd A, B, M, Q, R, P0;
  Eigen::VectorXd z_op;
};

/// Refuses the rig's options where they do not apply; the one place that names what each needs.
void check_rig_options(const Options& o, bool closed_loop) {
  const std::vector<CLI::Option*> rig{o.measure_opt,   o.sensor_noise_opt,  o.quantize_opt,
                                      o.seed_opt,      o.estimator_opt,     o.process_noise_opt,
                                      o.measurement_noise_opt, o.delay_opt};
  for (const CLI::Option* option : rig)
    if (option->count() && !closed_loop)
      throw UsageError(option->get_name() +
                       " sets up the rig of a closed loop: give it with --lqr or --controller");
  for (const CLI::Option* option : {o.sensor_noise_opt, o.quantize_opt, o.seed_opt, o.estimator_opt})
    if (option->count() && !o.measure_opt->count())
      throw UsageError(option->get_name() + " needs --measure, the measured states");
  for (const CLI::Option* option : {o.process_noise_opt, o.measurement_noise_opt})
    if (option->count() && !o.estimator_opt->count())
      throw UsageError(option->get_name() + " sets up the estimator: give it with --estimator kalman|ekf");
  if (o.estimator_opt->count() && o.estimator != "kalman" && o.estimator != "ekf")
    throw UsageError("--estimator: expected kalman or ekf, got '" + ipend::shown(o.estimator) + "'");
  if (o.estimator_opt->count() && !o.process_noise_opt->count())
    throw UsageError("--estimator needs --process-noise, the 2n + 2 variances per sample of the "
                     "filter's process noise");
  if (o.delay < 0 || o.delay > 100000)
    throw UsageError("--delay: must be in [0, 100000] samples, got " + std::to_string(o.delay));
  if (o.seed_opt->count() && !o.sensor_noise_opt->count())
    throw UsageError("--seed draws the sensor noise: give it with --sensor-noise");
  if (o.seed < 0) throw UsageError("--seed: must be >= 0, got " + std::to_string(o.seed));
}

/// The sensor, estimator and delay of the options for `plan`'s controller; `start` is the
/// estimator's initial prediction (the nominal start state).
Rig make_rig(const Options& o, const ipend::Model<double>& model, const ipend::Plan& plan,
             const Eigen::VectorXd& start) {
  Rig rig;
  rig.delay = o.delay;
  const int nz = 2 * model.nv();
  ipend::SensorSpec spec;
  if (o.measure_opt->count()) {
    rig.measured = true;
    try {
      spec.measured = ipend::state_indices(model.links(), o.measure, "--measure");
    } catch (const ipend::InvalidArgument& e) {
      throw UsageError(e.what());
    }
  } else {  // --delay alone: the exact state, late
    for (int i = 0; i < nz; ++i) spec.measured.push_back(i);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(spec.measured.size());
  if (o.sensor_noise_opt->count()) {
    spec.noise = ipend::cli::parse_number_list("--sensor-noise", o.sensor_noise);
    ipend::cli::require_size("--sensor-noise", spec.noise, m, "one standard deviation per --measure name");
  }
  if (o.quantize_opt->count()) {
    const Eigen::VectorXd counts = ipend::cli::parse_number_list("--quantize", o.quantize);
    ipend::cli::require_size("--quantize", counts, 2, "counts per metre of the cart, counts per revolution of the angles");
    spec.counts_per_meter = counts(0);
    spec.counts_per_revolution = counts(1);
  }
  spec.seed = static_cast<std::uint64_t>(o.seed);
  try {
    rig.sensor = std::make_unique<ipend::Sensor>(spec, model.links());
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::option_error(e, {{"noise", "--sensor-noise"},
                                       {"counts_per_meter", "--quantize"},
                                       {"counts_per_revolution", "--quantize"}});
  }
  if (!o.estimator_opt->count()) {
    if (o.measure_opt->count() && m < nz) {
      const std::vector<std::string> names = ipend::state_names(model.links());
      for (int i = 0; i < nz; ++i)
        if (std::find(spec.measured.begin(), spec.measured.end(), i) == spec.measured.end())
          throw UsageError("--measure: " + names[static_cast<std::size_t>(i)] +
                           " is not measured: give --estimator kalman|ekf to estimate it, or "
                           "measure every state");
    }
    return rig;
  }
  const Eigen::VectorXd q = ipend::cli::variances("--process-noise", o.process_noise, nz,
                                                   "one variance per state entry x, theta.., xdot, ..", false);
  const Eigen::VectorXd r =
      o.measurement_noise_opt->count()
          ? ipend::cli::variances("--measurement-noise", o.measurement_noise, m, "one variance per --measure name", true)
          : rig.sensor->error_variance();
  // The sensor's own variance, when it is the default, is 0 for an exact output.
  const std::vector<std::string> names = ipend::state_names(model.links());
  for (Eigen::Index i = 0; i < m; ++i)
    if (!(r(i) > 0)) {
      const int state = spec.measured[static_cast<std::size_t>(i)];
      throw UsageError("--measurement-noise: needed, " + names[static_cast<std::size_t>(state)] +
                       (state <= model.links()
                            ? " has neither --sensor-noise nor --quantize (its error variance would be 0)"
                            : " has no --sensor-noise (rates are not quantized; its error variance would be 0)"));
    }
  const Eigen::MatrixXd C = ipend::output_matrices(model, spec.measured).C;
  const Eigen::MatrixXd Q = q.asDiagonal(), R = r.asDiagonal();
  rig.Q = Q;
  rig.R = R;
  // The filters' own checks (a variance too large to be finite, …) as the options they come from.
  const auto filter_error = [](const ipend::InvalidArgument& e) {
    const std::string what = e.what();
    if (what.rfind("R", 0) == 0) return UsageError("--measurement-noise (or the sensor's own variance): " + what);
    if (what.rfind("Q", 0) == 0 || what.rfind("P0", 0) == 0) return UsageError("--process-noise: " + what);
    if (what.rfind("C:", 0) == 0) return UsageError("--measure: " + what.substr(3));
    return UsageError(what);
  };
  if (o.estimator == "ekf") {
    rig.P0 = Q + C.transpose() * R * C;
    try {
      rig.estimator = std::make_unique<ipend::ExtendedKalmanFilter<>>(model, plan.dt, C, Q, R, start, rig.P0);
    } catch (const ipend::InvalidArgument& e) {
      throw filter_error(e);
    }
    return rig;
  }
  // kalman: the steady-state filter (dlqe) of the zero-order-hold linearization at --at.
  const Eigen::VectorXd target = equilibrium_target(model, o);
  const ipend::DiscreteSystem<double> d =
      ipend::c2d(ipend::linearize(model, target.head(model.nv())), plan.dt);
  ipend::Kalman<double> k;
  try {
    k = ipend::dlqe(d.A, C, Q, R);
  } catch (const ipend::InvalidArgument& e) {
    throw filter_error(e);
  }
  try {
    rig.estimator = std::make_unique<ipend::KalmanFilter>(ipend::steady_state_filter(d, C, Q, R, k, target, 0.0, start));
  } catch (const ipend::InvalidArgument& e) {
    throw filter_error(e);
  }
  rig.A = d.A;
  rig.B = d.B;
  rig.M = k.gain;
  rig.z_op = target;
  rig.P0 = k.P;
  return rig;
}

void run(const Options& o) {
  ipend::cli::one_standard_input(
      {{"the model", o.model}, {"--controller", o.controller}, {"--u-table", o.u_table}});
  const ipend::Description d = ipend::cli::read_model(o.model);
  const ipend::Model<double> model(d);
  if (!o.out.empty()) ipend::cli::check_output("-o", o.out, {o.model, o.controller, o.u_table});
  const int modes = (o.controller.empty() ? 0 : 1) + (o.lqr ? 1 : 0) + (o.u_table.empty() ? 0 : 1);
  if (modes > 1) throw UsageError("--controller, --lqr and --u-table exclude each other: give one");
  if (modes == 1 && (!o.pulse.empty() || !o.step.empty() || !o.sine.empty()))
    throw UsageError(std::string(o.lqr                  ? "--lqr"
                                 : o.controller.empty() ? "--u-table"
                                                        : "--controller") +
                     " cannot be combined with --pulse, --step or --sine");
  check_controller_options(o);
  // The initial state: --q0 (numbers or a name), else --at's equilibrium, else the plan's start
  // (--controller), else 0; --v0, else the plan's start, else 0.
  const int nv = model.nv();
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(nv), v0 = Eigen::VectorXd::Zero(nv);
  if (o.at_opt->count() && !ipend::cli::is_equilibrium_name(o.at))
    throw UsageError("--at: expected an equilibrium name (upright, downward, up-down, ...), got '" +
                     ipend::json_fields::printable(o.at) + "'; give positions with --q0");
  if (o.at_opt->count()) q0 = ipend::cli::positions(model, "--at", o.at);
  if (o.q0_opt->count()) q0 = ipend::cli::positions(model, "--q0", o.q0);
  if (o.v0_opt->count()) v0 = ipend::cli::rates(model.links(), "--v0", o.v0);
  std::unique_ptr<ipend::Plan> plan;
  if (!o.controller.empty())
    plan = std::make_unique<ipend::Plan>(load_plan(o.controller, model, o.u_max));
  if (o.lqr) plan = std::make_unique<ipend::Plan>(lqr_plan(model, o));
  check_rig_options(o, plan != nullptr);
  const bool from_plan = plan && !o.controller.empty();
  if (!o.t_end_opt->count() && !from_plan)
    throw UsageError("--t-end is required (except with --controller: then the plan's end)");
  if (from_plan) {  // start where the plan starts unless told otherwise
    if (!o.q0_opt->count() && !o.at_opt->count()) q0 = plan->z.col(0).head(model.nv());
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
  const bool fixed_step = so.stepper == ipend::Stepper::rk4;
  for (const CLI::Option* tolerance : {o.rtol_opt, o.atol_opt})
    if (fixed_step && tolerance->count())
      throw UsageError(tolerance->get_name() +
                       ": is a tolerance of the adaptive steppers (dopri5, bulirsch_stoer); rk4 "
                       "takes fixed steps of --h");
  if (!fixed_step && o.h_opt->count())
    throw UsageError("--h: is rk4's step; " + o.stepper +
                     " chooses its own steps from --rtol and --atol");
  so.rtol = o.rtol;
  so.atol = o.atol;
  so.step = o.h;
  if (o.rail_opt->count() ? !(o.rail > 0.0) || !std::isfinite(o.rail) : false)
    throw ipend::cli::UsageError("--rail: must be > 0, got " + ipend::format_number(o.rail));
  if (o.rail > 0.0) {
    const double rail = o.rail;
    so.stop = [rail](double, const ipend::StateRef& z) { return std::abs(z(0)) > rail; };
  }
  // Too many samples: the run's length over --dt, so both are named (a --t-end far too long is
  // the usual cause, and --dt has a default); the library names its field dt alone.
  if (std::isfinite(so.dt) && so.dt > 0.0 && so.t_end > so.t0 &&
      !((so.t_end - so.t0) / so.dt <= 1e12))
    throw UsageError("--t-end: " + ipend::format_number(so.t_end - so.t0) + " s at --dt " +
                     ipend::format_number(so.dt) + " gives " +
                     ipend::format_number(std::round((so.t_end - so.t0) / so.dt)) +
                     " samples, more than the 1e12 of a run: shorten the run or raise --dt");
  try {
    ipend::check_simulation_options(so);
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
  warn_late_inputs(o, so.t_end);
  if (!o.u_table.empty()) {
    std::vector<double> times, values;
    read_input_table(o.u_table, model.input() == ipend::Input::force, times, values);
    try {
      input = ipend::InputSignal::held(std::move(times), std::move(values));
    } catch (const ipend::InvalidArgument& e) {
      throw UsageError("--u-table: " + o.u_table + ": " + e.what());
    }
  }
  ipend::cli::warn_ill_conditioned("simulate", ipend::mass_matrix_condition_estimate(model, q0),
                                   "at the initial state");

  Progress progress(so.t0, so.t_end, !o.quiet);
  so.on_step = [&progress](double t) { progress(t); };
  // --report: the energy balance E - E0 + dissipated - work, the integrator's error (the
  // simplified model has none: its links do not act on the cart).
  so.energy_balance = o.report && !d.simplified;
  double e0 = 0.0, drift = 0.0, balance = 0.0, peak_u = 0.0, peak_x = 0.0;
  std::size_t k = 0;
  ipend::SimulationResult r;
  // To a temporary file renamed on success: a run that fails leaves no CSV (nor a partial one).
  // The rig, when an option sets one up: the estimator starts at the plan's first state (for
  // --lqr its target).
  const bool on_rig = plan && (o.measure_opt->count() || o.delay_opt->count());
  Rig rig;
  if (on_rig) rig = make_rig(o, model, *plan, plan->z.col(0));
  const auto write = [&](std::ostream& out) {
    std::unique_ptr<ipend::CsvWriter> csv;
    std::unique_ptr<ipend::FeedbackCsvWriter> rig_csv;
    if (on_rig && rig.measured)
      rig_csv = std::make_unique<ipend::FeedbackCsvWriter>(out, model.links(), rig.sensor->spec().measured,
                                                           rig.estimator != nullptr);
    else
      csv = std::make_unique<ipend::CsvWriter>(out, model.links());
    const std::function<void(const ipend::Sample&)> observer = [&](const ipend::Sample& s) {
      if (csv) (*csv)(s);
      const double e = s.kinetic + s.potential;
      if (k++ == 0) e0 = e;
      drift = std::max(drift, std::abs(e - e0));
      balance = std::max(balance, std::abs(e - e0 + s.dissipated - s.work));
      peak_x = std::max(peak_x, std::abs(s.z(0)));
      if (!plan) peak_u = std::max(peak_u, std::abs(input(s.t, s.z)));
    };
    if (on_rig) {
      const ipend::Plan& pl = *plan;
      ipend::OutputFeedback loop;
      loop.sensor = rig.sensor.get();
      loop.estimator = rig.estimator.get();
      loop.delay = rig.delay;
      r = ipend::simulate_output_feedback(
          model, z0,
          [&](double t, const ipend::StateRef& z_hat) {
            const double u = pl.control(t, z_hat);
            peak_u = std::max(peak_u, std::abs(u));
            return u;
          },
          pl.dt, loop, so,
          [&](const ipend::Sample& s, const Eigen::VectorXd& y, const Eigen::VectorXd& z_hat) {
            if (rig_csv) (*rig_csv)(s, y, z_hat);
            observer(s);
          });
    } else if (plan) {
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
  try {
    if (o.out.empty()) {
      write(std::cout);
      std::cout.flush();
      if (!std::cout) throw std::runtime_error("writing the CSV to standard output failed");
    } else {
      ipend::cli::write_file_atomically("-o", o.out, {o.model, o.controller, o.u_table}, write);
    }
  } catch (const ipend::SimulationError& e) {
    // The library's hint is about error control; a fixed-step run has none.
    std::string what = e.what();
    const std::string hint = "tighten tolerances";
    const std::size_t at = what.find(hint);
    if (fixed_step && at != std::string::npos)
      what.replace(at, hint.size(), "shorten the step --h");
    throw UsageError(what);
  }
  if (r.stopped && !o.quiet)
    std::fprintf(stderr, "ipend simulate: stopped at t = %g s: |x| > %g m (--rail)\n", r.t_final,
                 o.rail);
  if (modes == 1 && !o.quiet) {
    std::string target;
    if (plan) {
      const double err = ipend::wrapped_error_norm(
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
  if (o.report) {
    char tail[160];
    if (d.simplified)
      std::snprintf(tail, sizeof tail, "no energy balance (simplified model)");
    else
      std::snprintf(tail, sizeof tail,
                    "energy balance max |E - E0 + dissipated - work| = %.3g J (integrator error)",
                    balance);
    std::fprintf(stderr,
                 "ipend simulate: %zu samples, %zu steps, %zu evaluations, %.3f s wall time; "
                 "max |E - E0| = %.3g J (%.3g of |E0|); %s\n",
                 r.samples, r.steps, r.evaluations, progress.elapsed(), drift,
                 e0 != 0.0 ? drift / std::abs(e0) : 0.0, tail);
  }
}

/// The options of a closed loop and its rig, shared by simulate and export-controller.
void add_closed_loop_options(CLI::App& app, Options& o) {
  app.add_option("--controller", o.controller,
                 "closed loop: replay a plan CSV of `ipend swingup` (u = clamp(u* - K (z - "
                 "z*), +-u_max) held over each of its samples); starts at its first state");
  app.add_flag("--lqr", o.lqr,
               "closed loop: discrete LQR about --at for a zero-order hold at --sample-time");
  app.add_option("--u-table", o.u_table,
                 "open loop: replay a recorded input, a CSV with columns t and u (or force), "
                 "each value held until the next time");
  o.u_max_opt = ipend::cli::real(app.add_option(
      "--u-max", o.u_max, "input bound of --controller (required) and --lqr (default none)"));
  o.at_opt = app.add_option("--at", o.at,
                             "equilibrium (upright, downward, up-down, ...): the initial "
                             "positions unless --q0, and --lqr's target (default upright)");
  o.q_diag_opt = app.add_option("--q-diag", o.q_diag,
                                 "--lqr: state weights, 2n + 2 numbers >= 0 (default all 1)");
  o.r_opt =
      ipend::cli::real(app.add_option("--r", o.r, "--lqr: input weight > 0 (default 1)"));
  o.sample_time_opt = ipend::cli::real(app.add_option(
      "--sample-time", o.sample_time, "--lqr: controller sample time [s] (default 0.01)"));
  o.measure_opt = app.add_option("--measure", o.measure,
                                  "rig: the measured states, comma-separated names (x, "
                                  "theta1..thetaN, x_dot, theta1_dot..); adds y_ columns");
  o.sensor_noise_opt = app.add_option(
      "--sensor-noise", o.sensor_noise,
      "rig: Gaussian noise, one standard deviation per --measure name (default none)");
  o.quantize_opt = app.add_option(
      "--quantize", o.quantize,
      "rig: encoder resolution of the positions, counts per metre (cart) and counts per "
      "revolution (angles), e.g. 50000,4096 (0: none)");
  o.seed_opt = ipend::cli::whole(app.add_option("--seed", o.seed, "rig: seed of the sensor noise (default 1)"));
  o.estimator_opt = app.add_option(
      "--estimator", o.estimator,
      "rig: kalman (steady-state filter of the linearization at --at) or ekf (extended "
      "Kalman filter on the RK4 step); adds _hat columns");
  o.process_noise_opt = app.add_option(
      "--process-noise", o.process_noise,
      "--estimator: process-noise variances per sample, 2n + 2 numbers >= 0");
  o.measurement_noise_opt = app.add_option(
      "--measurement-noise", o.measurement_noise,
      "--estimator: measurement variances, one > 0 per --measure name (default the "
      "sensor's: noise^2 + resolution^2/12)");
  o.delay_opt = ipend::cli::whole(app.add_option(
      "--delay", o.delay, "rig: input delay in controller samples (default 0)"));
}

const ipend::cli::Registration registration{
    {"simulate",
     "Integrate a model file (open loop, a swing-up plan or LQR) and write t, q, v, force, "
     "energies as CSV",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Writes the CSV t,x,theta1..thetaN,x_dot,theta1_dot..,force,kinetic,potential: one row "
           "at t0 + k dt (k = 0, 1, ...; times printed as the shortest decimal that reads back) "
           "and one at --t-end. Open loop: --pulse, --step, --sine (each may be repeated; they "
           "add up) or --u-table; they are cart forces [N], or cart accelerations [m/s^2] for "
           "models with \"input\": \"acceleration\". Closed loop: --controller or --lqr; "
           "on a rig (docs/ESTIMATION.md) with --measure, --sensor-noise, --quantize, --seed, "
           "--estimator and --delay, the CSV adds y_<name> per measured state and, with "
           "--estimator, <name>_hat per state (both as of the last controller sample). "
           "Initial state: --q0 (numbers, pi allowed, or an equilibrium name), else --at's "
           "equilibrium, else 0. Lists and names: docs/CLI.md.\n"
           "Errors: one line on stderr, exit code 2; no CSV is left behind.\n"
           "Example: ipend simulate examples/models/double.json --t-end 5 --at upright --pulse "
           "0.2,0,0.1 -o run.csv");
       app.add_option("model", o->model,
                      "model file (JSON, docs/MODEL.md section 7; - for standard input)")
           ->required();
       o->t_end_opt = ipend::cli::real(app.add_option(
           "--t-end", o->t_end, "horizon [s] (with --controller: default the plan's end)"));
       o->dt_opt = ipend::cli::real(
           app.add_option("--dt", o->dt,
                          "output sample interval [s] (default 0.01; closed loop: the "
                          "controller's sample time)"));
       o->q0_opt = app.add_option(
           "--q0,--q", o->q0,
           "initial (--q is an alias) x, theta1..thetaN (model's frame; pi allowed) or an "
           "equilibrium name (upright, downward, up-down, ...); default "
           "--at's equilibrium, else 0");
       o->v0_opt =
           app.add_option("--v0,--v", o->v0,
                          "initial (--v is an alias) x_dot, theta1_dot..thetaN_dot (default 0)");
       app.add_option("--pulse", o->pulse,
                      "input pulse A,t_start,t_end: u = A on [t_start, t_end); repeatable")
           ->allow_extra_args(false);
       app.add_option("--step", o->step, "input step A,t0: u = A from t0 on; repeatable")
           ->allow_extra_args(false);
       app.add_option("--sine", o->sine, "sine input A,freq_hz: u = A sin(2 pi f t); repeatable")
           ->allow_extra_args(false);
       app.add_option("--stepper", o->stepper, "dopri5 (default), rk4 or bulirsch_stoer");
       o->rtol_opt = ipend::cli::real(app.add_option(
           "--rtol", o->rtol, "relative tolerance, adaptive steppers (default 1e-8)"));
       o->atol_opt = ipend::cli::real(app.add_option(
           "--atol", o->atol, "absolute tolerance, adaptive steppers (default 1e-10)"));
       o->h_opt = ipend::cli::real(app.add_option("--h", o->h, "rk4 step [s] (default 1e-3)"));
       o->rail_opt = ipend::cli::real(
           app.add_option("--rail", o->rail, "stop once |x| exceeds this [m], > 0"));
       app.add_option("-o,--output", o->out, "CSV file (default: standard output)");
       app.add_flag("-q,--quiet", o->quiet, "no progress on stderr");
       app.add_flag("--report", o->report,
                    "print steps, wall time, the energy change and the energy balance (E - E0 + "
                    "dissipated - work: the integrator's error) on stderr");
       add_closed_loop_options(app, *o);
       return [o]() { run(*o); };
     }}};


struct ExportOptions : Options {
  std::string name = "ipend_controller";
};

/// `ipend export-controller`: the closed loop's controller (and filter) as a C99 header.
void run_export(const ExportOptions& o) {
  ipend::cli::one_standard_input({{"the model", o.model}, {"--controller", o.controller}});
  const ipend::Description description = ipend::cli::read_model(o.model);
  const ipend::Model<double> model(description);
  ipend::cli::check_output("-o", o.out, {o.model, o.controller});
  if (!o.u_table.empty()) throw UsageError("--u-table is an open-loop input: export-controller exports --lqr or --controller");
  if (o.controller.empty() == !o.lqr) throw UsageError("give one controller to export: --lqr or --controller");
  check_controller_options(o);
  if (o.seed_opt->count())
    throw UsageError("--seed draws the simulated sensor noise: the exported controller has none");
  check_rig_options(o, true);
  for (const CLI::Option* sensor : {o.sensor_noise_opt, o.quantize_opt})
    if (sensor->count() && !o.estimator_opt->count())
      throw UsageError(sensor->get_name() +
                       " only sets the filter's default measurement variances in the export: give it with --estimator");
  const ipend::Plan plan = o.lqr ? lqr_plan(model, o) : load_plan(o.controller, model, o.u_max);
  const Rig rig = make_rig(o, model, plan, plan.z.col(0));
  ipend::ControllerExport c;
  c.name = o.name;
  c.plan = plan;
  c.measured = rig.sensor->spec().measured;
  c.delay = rig.delay;
  if (rig.estimator && o.estimator == "ekf") {
    c.filter = c.ekf = true;
    c.model = description;
    c.Q = rig.Q;
    c.R = rig.R;
    c.P0 = rig.P0;
    c.start = plan.z.col(0);
  } else if (rig.estimator) {
    c.filter = true;
    c.A = rig.A;
    c.B = rig.B;
    c.M = rig.M;
    c.z_op = rig.z_op;
    c.start = plan.z.col(0);
  }
  try {
    ipend::cli::write_file_atomically("-o", o.out, {o.model, o.controller},
                                      [&](std::ostream& out) { ipend::export_controller_c(out, c); });
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::option_error(e, {{"name", "--name"}});
  }
}

const ipend::cli::Registration export_registration{
    {"export-controller",
     "Write the closed loop's controller (LQR or a swing-up plan, with its Kalman filter and "
     "delay) as one C99 header",
     [](CLI::App& app) {
       auto o = std::make_shared<ExportOptions>();
       app.footer(
           "Writes NAME_init(&state) and NAME_step(&state, y, &u): what `ipend simulate` runs "
           "with the same options at each controller sample (--measure's states as y, the "
           "steady-state filter of --estimator kalman, --delay, the bound --u-max), as fixed-size "
           "arrays and plain loops (C99, <math.h> only, no allocation; with --estimator ekf the "
           "model's dynamics, an RK4 step and complex-step Jacobians, <tgmath.h>). Without --estimator, "
           "--measure must list every state (default all, in the order of z). docs/ESTIMATION.md.\n"
           "Errors: one line on stderr, exit code 2; no file is left behind.\n"
           "Example: ipend export-controller examples/models/single.json --lqr --measure "
           "x,theta1 --quantize 50000,4096 --estimator kalman --process-noise "
           "1e-10,1e-10,1e-6,1e-4 --u-max 20 -o ctrl.h");
       app.add_option("model", o->model, "model file (JSON, docs/MODEL.md section 7; - for standard input)")
           ->required();
       app.add_option("-o,--output", o->out, "the C header to write")->required();
       app.add_option("--name", o->name, "prefix of every C name (default ipend_controller)");
       add_closed_loop_options(app, *o);
       return [o]() { run_export(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_simulate
