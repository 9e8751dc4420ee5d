// SPDX-License-Identifier: MIT
#pragma once

/// Simulation of a Model with Boost.Odeint: ż = f(z, t), z = (q, v), f = (v, q̈(q, v, u(t, z))),
/// sampled at a fixed rate through dense output. The only ipend header that needs Boost.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <boost/numeric/odeint/stepper/bulirsch_stoer_dense_out.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include "ipend/core/check.hpp"
#include "ipend/algorithm/forward_dynamics.hpp"
#include "ipend/model/friction.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/kinematics.hpp"
#include "ipend/model/model.hpp"
#include "ipend/integration/time_grid.hpp"

namespace ipend {

/// A simulation that cannot go on: the state or the input became non-finite, the step size
/// underflowed, or the step budget ran out. what() says which and at what time.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The state z = (q, v) as the input and the observers see it (no copy, no allocation).
using StateRef = Eigen::Ref<const Eigen::VectorXd>;

/// The model's input u(t, z): the cart force F [N], or the cart acceleration ẍ [m/s²] for
/// `input: acceleration` models. `breakpoints` are the times where u jumps or kinks: the
/// integrator stops exactly there and restarts, so a discontinuity costs no accuracy.
class InputSignal {
 public:
  using Function = std::function<double(double t, const StateRef& z)>;

  /// u = 0.
  InputSignal() : f_([](double, const StateRef&) { return 0.0; }) {}
  /// State feedback u = f(t, z) (closed loop); give the times where f jumps, if any.
  InputSignal(Function f, std::vector<double> breakpoints = {})
      : f_(std::move(f)), breakpoints_(std::move(breakpoints)) {
    if (!f_) throw InvalidArgument("input: the feedback function is empty");
    std::sort(breakpoints_.begin(), breakpoints_.end());
    for (double b : breakpoints_) detail::require_finite("input.breakpoints", b);
  }

  static InputSignal zero() { return InputSignal(); }
  /// u = A for t_start ≤ t < t_end, else 0 (the paper's push: pulse(0.2, 0, 0.1)).
  static InputSignal pulse(double amplitude, double t_start, double t_end) {
    detail::require_finite("pulse.amplitude", amplitude);
    detail::require_finite("pulse.t_start", t_start);
    detail::require_finite("pulse.t_end", t_end);
    if (!(t_end > t_start))
      detail::fail("pulse.t_end", "must be > t_start (" + format_number(t_start) + "), got " +
                                      format_number(t_end));
    return InputSignal(
        [=](double t, const StateRef&) { return t >= t_start && t < t_end ? amplitude : 0.0; },
        {t_start, t_end});
  }
  /// u = A for t ≥ t0, else 0.
  static InputSignal step(double amplitude, double t0) {
    detail::require_finite("step.amplitude", amplitude);
    detail::require_finite("step.t0", t0);
    return InputSignal([=](double t, const StateRef&) { return t >= t0 ? amplitude : 0.0; }, {t0});
  }
  /// u = A sin(2π f t + phase).
  static InputSignal sine(double amplitude, double freq_hz, double phase = 0.0) {
    detail::require_finite("sine.amplitude", amplitude);
    detail::require_finite("sine.freq_hz", freq_hz);
    detail::require_finite("sine.phase", phase);
    return InputSignal([=](double t, const StateRef&) {
      return amplitude * std::sin(2.0 * EIGEN_PI * freq_hz * t + phase);
    });
  }
  /// Piecewise-linear through (times[k], values[k]), times strictly increasing; held constant
  /// before the first and after the last point.
  static InputSignal table(std::vector<double> times, std::vector<double> values) {
    check_points(times, values);
    auto t_ = std::make_shared<const std::vector<double>>(times);
    auto u_ = std::make_shared<const std::vector<double>>(std::move(values));
    return InputSignal(
        [t_, u_](double t, const StateRef&) {
          const std::vector<double>& ts = *t_;
          const std::vector<double>& us = *u_;
          if (t <= ts.front()) return us.front();
          if (t >= ts.back()) return us.back();
          const std::size_t k =
              static_cast<std::size_t>(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
          const double w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
          return us[k - 1] + w * (us[k] - us[k - 1]);
        },
        std::move(times));
  }
  /// Piecewise constant (a zero-order hold): u = values[k] for times[k] ≤ t < times[k+1],
  /// values.front() before times.front(), values.back() from times.back() on; times strictly
  /// increasing (a recorded digital input, e.g. the u column of a plan).
  static InputSignal held(std::vector<double> times, std::vector<double> values) {
    check_points(times, values);
    auto t_ = std::make_shared<const std::vector<double>>(times);
    auto u_ = std::make_shared<const std::vector<double>>(std::move(values));
    return InputSignal(
        [t_, u_](double t, const StateRef&) {
          const std::vector<double>& ts = *t_;
          const std::size_t k =
              static_cast<std::size_t>(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
          return (*u_)[k == 0 ? 0 : k - 1];
        },
        std::move(times));
  }
  /// Any function of time u = f(t); give the times where f jumps, if any.
  static InputSignal of_time(std::function<double(double)> f,
                             std::vector<double> breakpoints = {}) {
    if (!f) throw InvalidArgument("input: the function of time is empty");
    return InputSignal([f = std::move(f)](double t, const StateRef&) { return f(t); },
                       std::move(breakpoints));
  }

  double operator()(double t, const StateRef& z) const { return f_(t, z); }
  /// Sorted times where u may jump or kink.
  const std::vector<double>& breakpoints() const { return breakpoints_; }

 private:
  /// The points of table() and held(): at least one, as many values as times, all finite,
  /// times strictly increasing (errors name "table.times[k]" and so on).
  static void check_points(const std::vector<double>& times, const std::vector<double>& values) {
    if (times.empty()) detail::fail("table", "needs at least 1 point, got 0");
    if (times.size() != values.size())
      detail::fail("table", "needs as many values as times, got " + std::to_string(values.size()) +
                                " values for " + std::to_string(times.size()) + " times");
    for (std::size_t k = 0; k < times.size(); ++k) {
      detail::require_finite(("table.times[" + std::to_string(k) + "]").c_str(), times[k]);
      detail::require_finite(("table.values[" + std::to_string(k) + "]").c_str(), values[k]);
      if (k > 0 && !(times[k] > times[k - 1]))
        detail::fail("table.times[" + std::to_string(k) + "]",
                     "must be > the previous time (" + format_number(times[k - 1]) + "), got " +
                         format_number(times[k]));
    }
  }

  Function f_;
  std::vector<double> breakpoints_;
};

/// The integration method (docs/SIMULATION.md: which to use when).
enum class Stepper {
  dopri5,         ///< Dormand–Prince 5(4), adaptive, dense output; the default
  rk4,            ///< classic Runge–Kutta 4, fixed step `SimulationOptions::step`
  bulirsch_stoer  ///< Bulirsch–Stoer extrapolation, adaptive, dense output; long, tight runs
};

inline const char* to_string(Stepper s) {
  switch (s) {
    case Stepper::dopri5:
      return "dopri5";
    case Stepper::rk4:
      return "rk4";
    case Stepper::bulirsch_stoer:
      return "bulirsch_stoer";
  }
  return "?";
}
inline Stepper parse_stepper(const std::string& text, const std::string& field = "stepper") {
  static constexpr Stepper all[] = {Stepper::dopri5, Stepper::rk4, Stepper::bulirsch_stoer};
  return detail::parse_enum(field, text, all);
}

/// One output sample, at t = t0 + k·dt (and at t_end).
struct Sample {
  double t;
  const Eigen::VectorXd& z;  ///< (q, v), angles in the model's frame
  double force;      ///< cart force F [N] (for acceleration input: the F that gives ẍ = u)
  double kinetic;    ///< T [J], the whole system
  double potential;  ///< V [J], zero at the pivot height
  /// With SimulationOptions::energy_balance: W(t) = ∫_t0^t F ẋ dt, the work done on the cart [J].
  double work = 0.0;
  /// With SimulationOptions::energy_balance: ∫_t0^t 2D(v) dt, the energy the friction took [J].
  double dissipated = 0.0;
};

struct SimulationOptions {
  double t0 = 0.0;
  double t_end = 10.0;  ///< horizon [s]
  double dt = 0.01;     ///< output sample interval [s]
  Stepper stepper = Stepper::dopri5;
  double rtol = 1e-8;          ///< relative tolerance (dopri5, bulirsch_stoer)
  double atol = 1e-10;         ///< absolute tolerance (dopri5, bulirsch_stoer)
  double step = 1e-3;          ///< rk4: largest step [s] (shortened to fit samples and breakpoints)
  double initial_step = 1e-4;  ///< adaptive steppers: first trial step [s]
  std::size_t max_steps = 100000000;  ///< internal steps before SimulationError
  /// Stop early when this returns true at a sample (e.g. |x| beyond the rail); that sample is
  /// still observed.
  std::function<bool(double t, const StateRef& z)> stop;
  /// Called after every internal step with the time reached (progress reports).
  std::function<void(double t)> on_step;
  /// Fill Sample::work and Sample::dissipated: the power F ẋ and 2D(v) integrated along the run
  /// (3-point Gauss–Legendre on every step, from the stepper's interpolant, or a cubic Hermite
  /// one for rk4), so that E(t) − E(t0) + dissipated − work is the integrator's error.
  bool energy_balance = false;
};

/// What a run did.
struct SimulationResult {
  double t_final = 0.0;         ///< time of the last sample
  Eigen::VectorXd z_final;      ///< state at t_final
  bool stopped = false;         ///< true when options.stop ended the run before t_end
  std::size_t samples = 0;      ///< samples observed
  std::size_t steps = 0;        ///< internal steps taken
  std::size_t evaluations = 0;  ///< right-hand-side evaluations
};

namespace detail {

/// Odeint's state z = (q, v): std::vector for a run-time link count, std::array (no resizing,
/// fixed loops) for a compile-time one.
template <int N>
using OdeState = std::conditional_t<N == Eigen::Dynamic, std::vector<double>,
                                    std::array<double, N == Eigen::Dynamic ? 1 : 2 * (N + 1)>>;

/// The state of `size` entries: zeros, or a copy of z.
template <int N>
OdeState<N> make_state(int size, const double* z = nullptr) {
  OdeState<N> s{};
  if constexpr (N == Eigen::Dynamic) s.resize(static_cast<std::size_t>(size));
  if (z) std::copy(z, z + size, s.begin());
  return s;
}

}  // namespace detail

/// The right-hand side ż = f(z, t) = (v, q̈) as Odeint calls it. Owns its Data workspace and does
/// not allocate per call. Inside a segment [t_lo, t_hi) ending at a breakpoint, the input is
/// evaluated at min(t, t_hi⁻): the left limit, so a jump at t_hi is not felt early.
template <int N = Eigen::Dynamic>
class OdeSystem {
 public:
  using State = detail::OdeState<N>;
  static constexpr int NZ = N == Eigen::Dynamic ? Eigen::Dynamic : 2 * (N + 1);

  OdeSystem(const Model<double, N>& model, const InputSignal& input)
      : model_(model), data_(model), input_(input), nv_(model.nv()) {}

  void operator()(const State& z, State& dz, double t) {
    ++evaluations_;
    const int nv = N == Eigen::Dynamic ? nv_ : N + 1;
    const Eigen::Map<const Eigen::Matrix<double, NZ, 1>> zz(z.data(), 2 * nv);
    if (!detail::all_finite(zz)) non_finite_state(zz, t);
    const double tu = t < t_hi_ ? t : t_left_;
    const double u = input_(tu, zz);
    if (!std::isfinite(u)) non_finite_input(u, tu);
    // z and u are checked above: the unchecked entry point skips checking them again.
    const typename Data<double, N>::VectorV& qdd =
        detail::forward_dynamics_unchecked(model_, data_, zz.head(nv), zz.tail(nv), u);
    for (int i = 0; i < nv; ++i) {
      dz[static_cast<std::size_t>(i)] = z[static_cast<std::size_t>(nv + i)];
      dz[static_cast<std::size_t>(nv + i)] = qdd(i);
    }
  }

  /// The input is held at its left limit from t_hi on (t_hi = +inf: no clamp).
  void set_segment_end(double t_hi) {
    t_hi_ = t_hi;
    t_left_ = std::nextafter(t_hi, -std::numeric_limits<double>::infinity());
  }
  std::size_t evaluations() const { return evaluations_; }
  Data<double, N>& data() { return data_; }

 private:
  template <typename Z>
  IPEND_COLD static void non_finite_state(const Z& zz, double t) {
    for (Eigen::Index i = 0; i < zz.size(); ++i)
      if (!std::isfinite(zz(i)))
        throw SimulationError("simulate: the state became non-finite near t = " + format_number(t) +
                              " (z[" + std::to_string(i) + "] = " + format_number(zz(i)) +
                              "); the motion diverged: tighten tolerances or check the model");
  }
  IPEND_COLD static void non_finite_input(double u, double tu) {
    throw SimulationError("simulate: the input is not finite: u(t = " + format_number(tu) +
                          ") = " + format_number(u));
  }

  const Model<double, N>& model_;
  Data<double, N> data_;
  const InputSignal& input_;
  int nv_;
  double t_hi_ = std::numeric_limits<double>::infinity();
  double t_left_ = std::numeric_limits<double>::infinity();
  std::size_t evaluations_ = 0;
};

namespace detail {

using ipend::grid_time;

inline void check_options(const SimulationOptions& o) {
  require_finite("t0", o.t0);
  require_finite("t_end", o.t_end);
  if (!(o.t_end > o.t0))
    fail("t_end", "must be > t0 (" + format_number(o.t0) + "), got " + format_number(o.t_end));
  require(std::isfinite(o.dt) && o.dt > 0.0, "dt", "> 0", o.dt);
  if (!((o.t_end - o.t0) / o.dt <= 1e12))
    fail("dt", "gives more than 1e12 samples over [t0, t_end], got " + format_number(o.dt));
  if (o.stepper == Stepper::rk4) {
    require(std::isfinite(o.step) && o.step > 0.0, "step", "> 0", o.step);
    if (!((o.t_end - o.t0) / o.step <= static_cast<double>(o.max_steps)))
      fail("step", "gives more than max_steps = " + std::to_string(o.max_steps) +
                       " rk4 steps over [t0, t_end], got " + format_number(o.step));
  } else {
    require(std::isfinite(o.rtol) && o.rtol >= 0.0, "rtol", ">= 0", o.rtol);
    require(std::isfinite(o.atol) && o.atol >= 0.0, "atol", ">= 0", o.atol);
    if (o.rtol == 0.0 && o.atol == 0.0) fail("atol", "rtol and atol cannot both be 0");
    require(std::isfinite(o.initial_step) && o.initial_step > 0.0, "initial_step", "> 0",
            o.initial_step);
  }
  if (o.max_steps == 0) fail("max_steps", "must be > 0, got 0");
}

/// Runs the sampling, segmenting and checking common to every stepper. `advance(b)` moves the
/// integrator's time towards b (never past it) and returns the time reached; `state_at(t)`
/// gives the state at a time within the last step; `restart(t, z)` starts a new segment.
template <int N>
class Driver {
 public:
  using State = OdeState<N>;

  Driver(const Model<double, N>& model, const InputSignal& input, const SimulationOptions& o,
         const std::function<void(const Sample&)>& observer)
      : model_(model),
        input_(input),
        o_(o),
        observer_(observer),
        sys_(model, input),
        data_(model),
        zs_(make_state<N>(2 * model.nv())),
        zv_(2 * model.nv()),
        nv_(model.nv()) {
    // Sample k at t0 + k dt; the last one at t_end (kept when t_end is off the grid).
    const double count = std::floor((o.t_end - o.t0) / o.dt * (1.0 + 1e-12));
    last_k_ = static_cast<std::size_t>(count);
    if (grid_time(o.t0, last_k_, o.dt) < o.t_end - 1e-12 * std::max(1.0, std::abs(o.t_end)))
      ++last_k_;
    step_start_ = o.t0;
  }

  OdeSystem<N>& system() { return sys_; }
  SimulationResult& result() { return result_; }

  double sample_time(std::size_t k) const {
    return k >= last_k_ ? o_.t_end : std::min(o_.t_end, grid_time(o_.t0, k, o_.dt));
  }
  bool done() const { return finished_; }
  /// Next sample time (t_end once all are taken).
  double next_sample() const { return sample_time(k_); }

  /// Segment ends: breakpoints strictly inside (t0, t_end), then t_end.
  std::vector<double> segment_ends() const {
    std::vector<double> ends;
    for (double b : input_.breakpoints())
      if (b > o_.t0 && b < o_.t_end && (ends.empty() || b > ends.back())) ends.push_back(b);
    ends.push_back(o_.t_end);
    return ends;
  }

  /// Emits every pending sample with time ≤ t, the state coming from state_at(ts, zs_).
  template <typename StateAt>
  void emit_until(double t, StateAt&& state_at) {
    while (!finished_ && sample_time(k_) <= t) {
      const double ts = sample_time(k_);
      double work = work_, dissipated = dissipated_;
      if (o_.energy_balance && ts > step_start_)
        add_power(step_start_, ts, state_at, work, dissipated);
      state_at(ts, zs_);
      emit(ts, work, dissipated);
    }
  }

  /// The step [step_start, t1] is done: its power integrals join the totals.
  template <typename StateAt>
  void end_step(double t1, StateAt&& state_at) {
    if (o_.energy_balance && t1 > step_start_)
      add_power(step_start_, t1, state_at, work_, dissipated_);
    step_start_ = t1;
  }
  /// A new segment starts at t (the integrals go on from the totals).
  void start_segment(double t) { step_start_ = t; }
  bool energy_balance() const { return o_.energy_balance; }
  /// Right-hand-side evaluations made for the energy balance, not for the motion.
  void count_extra_evaluations(std::size_t n) { extra_evaluations_ += n; }

  void count_step(double t, const State& z) {
    ++result_.steps;
    if (!all_finite(Eigen::Map<const Eigen::VectorXd>(z.data(), 2 * nv_))) non_finite_step(t);
    if (result_.steps > o_.max_steps)
      throw SimulationError("simulate: no progress: " + std::to_string(o_.max_steps) +
                            " steps reached at t = " + format_number(t) + " of t_end = " +
                            format_number(o_.t_end) + " (raise max_steps or loosen tolerances)");
    if (o_.on_step) o_.on_step(t);
  }

  void check_step_size(double t, double dt) const {
    if (!(dt > 64.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t))))
      throw SimulationError("simulate: the step size underflowed (dt = " + format_number(dt) +
                            ") at t = " + format_number(t) +
                            ": the stepper cannot make progress (stiff or singular motion?)");
  }

  void finish() {
    result_.evaluations = sys_.evaluations() - extra_evaluations_;
    finished_ = true;
  }

 private:
  IPEND_COLD static void non_finite_step(double t) {
    throw SimulationError("simulate: the state became non-finite at t = " + format_number(t) +
                          "; the motion diverged: tighten tolerances or check the model");
  }

  /// Adds ∫_a^b F ẋ dt to work and ∫_a^b 2D(v) dt to dissipated, 3-point Gauss–Legendre on
  /// the states state_at(t) gives.
  template <typename StateAt>
  void add_power(double a, double b, StateAt& state_at, double& work, double& dissipated) {
    const double c = 0.5 * (a + b), r = 0.5 * (b - a), x = std::sqrt(0.6);
    const double nodes[3] = {c - r * x, c, c + r * x}, weights[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    for (int i = 0; i < 3; ++i) {
      state_at(nodes[i], zp_);
      zv_ = Eigen::Map<const Eigen::VectorXd>(zp_.data(), 2 * nv_);
      const Eigen::VectorXd& zv = zv_;
      const double u = input_(nodes[i], zv);
      forward_dynamics(model_, data_, zv.head(nv_), zv.tail(nv_), u);
      work += r * weights[i] * data_.force * zv(nv_);
      dissipated += r * weights[i] * friction_power(model_, zv.tail(nv_));
    }
  }

  void emit(double ts, double work, double dissipated) {
    zv_ = Eigen::Map<const Eigen::VectorXd>(zs_.data(), 2 * nv_);
    const Eigen::VectorXd& zv = zv_;
    // The cart force and the energies are only for the observer: without one, samples are free.
    if (observer_) {
      const double u = input_(ts, zv);
      forward_dynamics(model_, data_, zv.head(nv_), zv.tail(nv_), u);
      const double T = kinetic_energy(model_, data_, zv.head(nv_), zv.tail(nv_));
      const double V = potential_energy(model_, data_, zv.head(nv_));
      observer_(Sample{ts, zv, data_.force, T, V, work, dissipated});
    }
    ++result_.samples;
    result_.t_final = ts;
    result_.z_final = zv;
    ++k_;
    if (k_ > last_k_) {
      finish();
    } else if (o_.stop && o_.stop(ts, zv)) {
      result_.stopped = true;
      finish();
    }
  }

  const Model<double, N>& model_;
  const InputSignal& input_;
  const SimulationOptions& o_;
  const std::function<void(const Sample&)>& observer_;
  OdeSystem<N> sys_;
  Data<double, N> data_;
  State zs_, zp_ = zs_;
  Eigen::VectorXd zv_;
  int nv_;
  std::size_t k_ = 0, last_k_ = 0, extra_evaluations_ = 0;
  double step_start_ = 0.0, work_ = 0.0, dissipated_ = 0.0;
  bool finished_ = false;
  SimulationResult result_;
};

/// Adaptive dense-output steppers (dopri5, Bulirsch–Stoer): step freely inside a segment, never
/// across its end; samples come from the stepper's interpolant (calc_state).
template <int N, typename Dense>
void run_dense(Driver<N>& drv, Dense& stepper, OdeState<N> z, const SimulationOptions& o) {
  OdeSystem<N>& sys = drv.system();
  double a = o.t0;
  const std::vector<double> ends = drv.segment_ends();
  for (std::size_t s = 0; s < ends.size() && !drv.done(); ++s) {
    const double b = ends[s];
    const double eps = 1e-13 * std::max(1.0, std::abs(b));
    sys.set_segment_end(s + 1 < ends.size() ? b : std::numeric_limits<double>::infinity());
    stepper.initialize(z, a, std::min(o.initial_step, b - a));
    drv.start_segment(a);
    drv.emit_until(a, [&](double, OdeState<N>& out) { out = stepper.current_state(); });
    while (!drv.done() && stepper.current_time() < b - eps) {
      const double t = stepper.current_time();
      if (t + stepper.current_time_step() > b)
        stepper.initialize(stepper.current_state(), t, b - t);
      drv.check_step_size(t, stepper.current_time_step());
      try {
        stepper.do_step(std::ref(sys));
      } catch (const boost::numeric::odeint::odeint_error& e) {
        throw SimulationError("simulate: the stepper cannot make progress at t = " +
                              format_number(t) + ": " + e.what());
      }
      const double t1 = stepper.current_time();
      drv.count_step(t1, stepper.current_state());
      const auto interpolant = [&](double ts, OdeState<N>& out) { stepper.calc_state(ts, out); };
      drv.emit_until(std::min(t1, b - eps), interpolant);
      drv.end_step(t1, interpolant);
    }
    z = stepper.current_state();
    a = b;
    // A sample at (or within rounding of) b takes the state at the segment's end.
    drv.emit_until(b, [&](double, OdeState<N>& out) { out = z; });
  }
}

/// Fixed-step rk4: equal steps ≤ o.step between consecutive sample times and breakpoints, so
/// samples fall on step ends (no interpolation).
template <int N>
void run_rk4(Driver<N>& drv, OdeState<N> z, const SimulationOptions& o) {
  boost::numeric::odeint::runge_kutta4<OdeState<N>> stepper;
  OdeSystem<N>& sys = drv.system();
  const std::vector<double> ends = drv.segment_ends();
  double a = o.t0;
  drv.emit_until(a, [&](double, OdeState<N>& out) { out = z; });
  for (std::size_t s = 0; s < ends.size() && !drv.done(); ++s) {
    const double b = ends[s];
    sys.set_segment_end(s + 1 < ends.size() ? b : std::numeric_limits<double>::infinity());
    while (!drv.done() && a < b) {
      const double stop = std::min(b, drv.next_sample());
      const long m = grid_pieces(stop - a, o.step);
      const double h = (stop - a) / static_cast<double>(m);
      for (long k = 0; k < m; ++k) {
        const double t = a + static_cast<double>(k) * h;
        if (drv.energy_balance()) {
          // A cubic Hermite interpolant of the step from z and ż at both ends.
          OdeState<N> z0 = z, f0 = z, f1 = z;
          sys(z0, f0, t);
          stepper.do_step(std::ref(sys), z, t, h);
          drv.count_step(t + h, z);
          sys(z, f1, t + h);
          drv.count_extra_evaluations(2);
          const auto hermite = [&](double ts, OdeState<N>& out) {
            const double s = (ts - t) / h, s2 = s * s, s3 = s2 * s;
            const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                         h11 = s3 - s2;
            for (std::size_t i = 0; i < out.size(); ++i)
              out[i] = h00 * z0[i] + h10 * h * f0[i] + h01 * z[i] + h11 * h * f1[i];
          };
          drv.end_step(t + h, hermite);
        } else {
          stepper.do_step(std::ref(sys), z, t, h);
          drv.count_step(t + h, z);
          drv.start_segment(t + h);
        }
      }
      a = stop;
      drv.emit_until(a, [&](double, OdeState<N>& out) { out = z; });
    }
  }
}

}  // namespace detail

/// Throws InvalidArgument naming the first bad field of o, as simulate() does before it starts:
/// t0 and t_end finite with t_end > t0; dt > 0 and at most 1e12 samples; for rk4 a step > 0 and
/// at most max_steps steps, otherwise rtol, atol ≥ 0 (not both 0) and initial_step > 0;
/// max_steps > 0. E.g. "t_end: must be > t0 (0), got -1".
inline void check_simulation_options(const SimulationOptions& o) { detail::check_options(o); }

/// Integrates the model from z0 = (q0, v0) under `input` and calls `observer` at every sample
/// t0, t0 + dt, …, t_end (or until options.stop). Throws InvalidArgument for bad arguments and
/// SimulationError when the run cannot go on (non-finite state or input, no progress).
template <int N>
SimulationResult simulate(const Model<double, N>& model, const Eigen::VectorXd& z0,
                          const InputSignal& input, const SimulationOptions& options,
                          const std::function<void(const Sample&)>& observer) {
  detail::require_vector("z0", z0, 2 * model.nv());
  detail::check_options(options);
  detail::Driver<N> drv(model, input, options, observer);
  detail::OdeState<N> z = detail::make_state<N>(static_cast<int>(z0.size()), z0.data());
  namespace odeint = boost::numeric::odeint;
  using State = detail::OdeState<N>;
  switch (options.stepper) {
    case Stepper::dopri5: {
      auto stepper = odeint::make_dense_output(options.atol, options.rtol,
                                               odeint::runge_kutta_dopri5<State>());
      detail::run_dense(drv, stepper, std::move(z), options);
      break;
    }
    case Stepper::bulirsch_stoer: {
      // Error control on the interpolant too: samples are as accurate as the steps.
      odeint::bulirsch_stoer_dense_out<State> stepper(options.atol, options.rtol, 1.0, 1.0, 0.0,
                                                      true);
      detail::run_dense(drv, stepper, std::move(z), options);
      break;
    }
    case Stepper::rk4:
      detail::run_rk4(drv, std::move(z), options);
      break;
  }
  drv.finish();
  return drv.result();
}

/// A sampled-data (digital) closed loop: at t_k = t0 + k·period the controller reads the state
/// and its u_k = controller(t_k, z(t_k)) is held over [t_k, t_k+1) (zero-order hold); between
/// samples the motion is integrated by simulate() with `options` (stepper, tolerances; each
/// hold interval is one segment, so the jump of u costs no accuracy). The observer sees the
/// samples t_k, t_k + dt, … of every interval (dt = options.dt, at most the period: choose a
/// dt that divides the period for one uniform grid) and t_end, each once, with the u in force
/// from that time on. options.stop is checked at every
/// sample. Throws InvalidArgument for bad arguments (period ≤ 0), SimulationError when the run
/// cannot go on or the controller returns a non-finite u.
template <int N>
SimulationResult simulate_sampled(
    const Model<double, N>& model, const Eigen::VectorXd& z0,
    const std::function<double(double t, const StateRef& z)>& controller, double period,
    const SimulationOptions& options, const std::function<void(const Sample&)>& observer) {
  detail::require_vector("z0", z0, 2 * model.nv());
  detail::check_options(options);
  if (!(std::isfinite(period) && period > 0))
    detail::fail("period", "must be > 0 and finite, got " + format_number(period));
  if (!controller) throw InvalidArgument("controller: the function is empty");
  const double span = options.t_end - options.t0;
  if (!(span / period <= 1e9))
    detail::fail("period", "gives more than 1e9 samples, got " + format_number(period));
  const long intervals = grid_pieces(span, period);
  SimulationResult total;
  total.z_final = z0;
  double u = 0.0;
  const InputSignal hold([&u](double, const StateRef&) { return u; });
  Eigen::VectorXd z = z0;
  double work = 0.0, dissipated = 0.0;
  for (long k = 0; k < intervals; ++k) {
    double seg_work = 0.0, seg_dissipated = 0.0;
    const double a = detail::grid_time(options.t0, static_cast<std::size_t>(k), period);
    const double b = k + 1 == intervals
                         ? options.t_end
                         : detail::grid_time(options.t0, static_cast<std::size_t>(k + 1), period);
    u = controller(a, z);
    if (!std::isfinite(u))
      throw SimulationError("simulate: the controller's input is not finite at t = " +
                            format_number(a) + ": u = " + format_number(u));
    SimulationOptions seg = options;
    seg.t0 = a;
    seg.t_end = b;
    seg.dt = std::min(options.dt, b - a);
    seg.stop = nullptr;
    const bool last = k + 1 == intervals;
    const SimulationResult r = simulate(model, z, hold, seg, [&](const Sample& s) {
      // The interval's end is the next interval's start: shown there, with its new u.
      seg_work = s.work;  // the interval's last sample is at b: its integrals span [a, b]
      seg_dissipated = s.dissipated;
      if (total.stopped || (!last && s.t >= b)) return;
      if (observer) {
        if (options.energy_balance)  // the integrals from t0, not from this interval's start
          observer(Sample{s.t, s.z, s.force, s.kinetic, s.potential, work + s.work,
                          dissipated + s.dissipated});
        else
          observer(s);
      }
      ++total.samples;
      total.t_final = s.t;
      total.z_final = s.z;
      if (options.stop && options.stop(s.t, s.z)) total.stopped = true;
    });
    total.steps += r.steps;
    total.evaluations += r.evaluations;
    work += seg_work;
    dissipated += seg_dissipated;
    if (total.stopped) break;
    z = r.z_final;
    total.t_final = r.t_final;
    total.z_final = z;
  }
  return total;
}

/// Every sample of one simulate() run in memory: times, states (one column per sample), force and
/// energies: what a run did, not a planned motion (a Plan, control/trajectory_optimization.hpp).
struct RecordedRun {
  std::vector<double> t, force, kinetic, potential;
  std::vector<Eigen::VectorXd> z;
  SimulationResult result;

  std::size_t size() const { return t.size(); }
  double energy(std::size_t k) const { return kinetic[k] + potential[k]; }
  /// max_k |E_k − E_0| / |E_0|, E = T + V (the drift figure of a frictionless, unforced run).
  double max_relative_energy_drift() const {
    double worst = 0.0;
    for (std::size_t k = 0; k < size(); ++k)
      worst = std::max(worst, std::abs(energy(k) - energy(0)) / std::abs(energy(0)));
    return worst;
  }
};

/// The former name of RecordedRun.
using Trajectory [[deprecated("use ipend::RecordedRun")]] = RecordedRun;

/// simulate() into a RecordedRun.
template <int N>
RecordedRun simulate(const Model<double, N>& model, const Eigen::VectorXd& z0,
                     const InputSignal& input, const SimulationOptions& options) {
  RecordedRun tr;
  tr.result = simulate(model, z0, input, options, [&tr](const Sample& s) {
    tr.t.push_back(s.t);
    tr.z.push_back(s.z);
    tr.force.push_back(s.force);
    tr.kinetic.push_back(s.kinetic);
    tr.potential.push_back(s.potential);
  });
  return tr;
}

/// The CSV column names: t,x,theta1,…,thetaN,x_dot,theta1_dot,…,thetaN_dot,force,kinetic,potential.
inline std::vector<std::string> csv_columns(int links) {
  std::vector<std::string> c{"t"};
  for (const std::string& s : state_names(links)) c.push_back(s);
  for (const char* s : {"force", "kinetic", "potential"}) c.push_back(s);
  return c;
}

/// The fields of csv_columns for one sample, comma-separated, without the line's end.
inline std::string csv_fields(const Sample& s) {
  std::string line = format_number(s.t);
  for (Eigen::Index i = 0; i < s.z.size(); ++i) (line += ',') += format_number(s.z(i));
  for (double x : {s.force, s.kinetic, s.potential}) (line += ',') += format_number(x);
  return line;
}

/// The header row of `columns`.
inline void write_csv_header(std::ostream& out, const std::vector<std::string>& columns) {
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
}

/// Observer writing one CSV row per sample (shortest round-trip numbers), header row first.
class CsvWriter {
 public:
  CsvWriter(std::ostream& out, int links) : out_(&out) { write_csv_header(out, csv_columns(links)); }
  void operator()(const Sample& s) const { *out_ << csv_fields(s) + '\n'; }

 private:
  std::ostream* out_;
};

/// z = (q, v) from its two halves.
inline Eigen::VectorXd state(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  if (q.size() != v.size())
    detail::fail("v", "expected " + std::to_string(q.size()) + " entries (as many as q), got " +
                          std::to_string(v.size()));
  Eigen::VectorXd z(q.size() + v.size());
  z << q, v;
  return z;
}

}  // namespace ipend
