// SPDX-License-Identifier: MIT
// Batched evaluation without the GIL (forward_dynamics_batch, step_batch), the step of the
// environments (CartPendulum's _env_step, CartPendulumVector's _VectorEnvCore) and Gymnasium's
// CartPole equations (docs/PYTHON.md). Rows are split into `threads` contiguous parts, run on the
// process's ThreadPool with one workspace each; every row is computed by the same code whatever
// the split, so any thread count gives the same bits. One- and two-link models run as
// Model<double, 1> and Model<double, 2>, and their steps by ipend::step_rows in SIMD lanes.
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <ipend/integration/batch.hpp>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "thread_pool.hpp"

namespace ipend::python {
namespace {

/// Runs body(part, begin, end) over [0, rows) in `parts` contiguous parts on the thread pool. An
/// error is raised after every part has finished, the one of the lowest part first: the error
/// parts = 1 would give.
template <typename Body>
void run_rows(py::ssize_t rows, int parts, const Body& body) {
  if (parts <= 1 || rows < 2) {
    body(0, py::ssize_t(0), rows);
    return;
  }
  const py::ssize_t chunk = (rows + parts - 1) / parts;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(parts));
  ThreadPool::instance().run(parts, [&](int t) {
    const py::ssize_t b = std::min(rows, t * chunk), e = std::min(rows, (t + 1) * chunk);
    try {
      body(t, b, e);
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

/// f(model) with the fixed-size twin for one or two links.
template <typename F>
void dispatch(const PyModel& p, const F& f) {
  if (p.fixed1)
    f(*p.fixed1);
  else if (p.fixed2)
    f(*p.fixed2);
  else
    f(p.model);
}

/// body(model, sd, begin, end) for the parts of [0, rows) (run_rows), with the model's
/// fixed-size twin and a workspace of its own for each part.
template <typename Body>
void step_parts(const PyModel& p, py::ssize_t rows, int parts, const Body& body) {
  dispatch(p, [&](const auto& mod) {
    using M = std::decay_t<decltype(mod)>;
    run_rows(rows, parts, [&](int, py::ssize_t b, py::ssize_t e) {
      StepData<double, M::Links> sd(mod);
      body(mod, sd, b, e);
    });
  });
}

[[noreturn]] void fail_row(py::ssize_t row, const InvalidArgument& e) {
  throw InvalidArgument("row " + std::to_string(row) + ": " + e.what());
}

/// Whether the n values at z are all finite.
bool finite_row(const double* z, int n) {
  return Eigen::Map<const Eigen::VectorXd>(z, n).allFinite();
}

constexpr double kInf = std::numeric_limits<double>::infinity();

StepMethod parse_method(const std::string& s) {
  if (s == "rk4") return StepMethod::rk4;
  if (s == "euler") return StepMethod::semi_implicit_euler;
  fail("method", "unknown value '" + s + "' (expected one of rk4, euler)");
}

/// The environments' step parameters.
struct EnvParams {
  double dt = 0.02;
  int substeps = 1;
  StepMethod method = StepMethod::rk4;
  double x_threshold = 2.4;
  double theta_threshold = 0.2;
  std::vector<double> q_up;  ///< the upright state's angles q_1..q_n (index 0 unused)
};

/// The step parameters, checked (the Python classes check them first, with their own names).
EnvParams env_params(double dt, int substeps, const std::string& method, double x_threshold,
                     double theta_threshold, const double* q_up, int nv) {
  if (!(dt > 0 && std::isfinite(dt))) fail("dt", "must be > 0, got " + format_number(dt));
  if (substeps < 1) fail("substeps", "must be >= 1, got " + std::to_string(substeps));
  EnvParams ep;
  ep.dt = dt;
  ep.substeps = substeps;
  ep.method = parse_method(method);
  ep.x_threshold = x_threshold;
  ep.theta_threshold = theta_threshold;
  ep.q_up.assign(q_up, q_up + nv);
  return ep;
}

/// Whether an environment whose state is z (nz = 2 nv values) has ended: the cart left
/// |x| ≤ x_threshold, an angle left |wrap(θ_i − θ_i^up)| ≤ theta_threshold, or z is no longer
/// finite. NZ: nz when known at compile time (the loop then unrolls), else Eigen::Dynamic.
template <int NZ>
IPEND_ALWAYS_INLINE bool ended(const EnvParams& ep, const double* z, int nz) {
  const int n = NZ == Eigen::Dynamic ? nz : NZ;
  bool finite = true;  // |z_k| ≤ DBL_MAX fails for ±∞ and NaN; & (not &&): no branch per entry
  for (int k = 0; k < n; ++k) finite &= std::abs(z[k]) <= std::numeric_limits<double>::max();
  bool out = !finite || !(std::abs(z[0]) <= ep.x_threshold);
  for (int k = 1; k < n / 2 && !out && ep.theta_threshold < kInf; ++k) {
    const double d = z[k] - ep.q_up[static_cast<std::size_t>(k)];
    // Wrapping into [−π, π] (std::remainder, ~20 ns) only matters beyond the threshold.
    out = !(std::abs(d) <= ep.theta_threshold) &&
          !(std::abs(std::remainder(d, 2 * EIGEN_PI)) <= ep.theta_threshold);
  }
  return out;
}

/// The model's nv, or the row models' (they share it).
template <int N>
int nv_of(const Model<double, N>& m) {
  return m.nv();
}
template <int N>
int nv_of(const RowModels<N>& m) {
  return m.base().nv();
}

/// One environment step of rows [b, e) of Z (in place) under inputs U (dt in `substeps` steps
/// of step_rows); terminated[i] = ended(row i).
template <int N, typename Models>
void env_rows(const Models& m, StepData<double, N>& sd, const EnvParams& ep, double* Z,
              const double* U, bool* terminated, py::ssize_t b, py::ssize_t e) {
  constexpr int NZ = StepData<double, N>::NZ;
  const int nz = 2 * nv_of(m);
  step_rows(m, sd, Z, U, b, e, ep.dt / ep.substeps, ep.substeps, ep.method);
  for (py::ssize_t i = b; i < e; ++i) terminated[i] = ended<NZ>(ep, Z + i * nz, nz);
}

/// The model inputs of the environments' actions: u = ±force_mag for the discrete actions 1/0,
/// or the continuous action clipped to ±force_mag. The messages are CartPendulum's.
std::vector<double> env_inputs(py::handle actions, bool discrete, double force_mag,
                               py::ssize_t count) {
  py::array a = py::array::ensure(actions);
  if (!a) PyErr_Clear();
  const char kind = a ? a.dtype().kind() : 'O';
  const auto repr = [&] { return shown(actions); };  // only for a message
  std::vector<double> u(static_cast<std::size_t>(count));
  if (discrete) {
    if ((kind != 'i' && kind != 'u') || a.ndim() > 1 || a.size() != count)
      fail("action", "expected " + std::to_string(count) + " integer(s) in {0, 1}, got " + repr());
    const py::object ints = converted(a, py::dtype::of<std::int64_t>());
    const auto* p =
        reinterpret_cast<const std::int64_t*>(py::detail::array_proxy(ints.ptr())->data);
    for (py::ssize_t i = 0; i < count; ++i) {
      if (p[i] != 0 && p[i] != 1)
        fail("action",
             "expected " + std::to_string(count) + " integer(s) in {0, 1}, got " + repr());
      u[static_cast<std::size_t>(i)] = p[i] == 1 ? force_mag : -force_mag;
    }
    return u;
  }
  if ((kind != 'f' && kind != 'i' && kind != 'u') || a.size() != count)
    fail("action", "expected " + std::to_string(count) + " real number(s), got " + repr());
  const py::object reals = converted(a, py::dtype::of<double>());
  const auto* p = reinterpret_cast<const double*>(py::detail::array_proxy(reals.ptr())->data);
  for (py::ssize_t i = 0; i < count; ++i) {
    if (!std::isfinite(p[i])) fail("action", "must be finite, got " + repr());
    u[static_cast<std::size_t>(i)] = std::min(std::max(p[i], -force_mag), force_mag);
  }
  return u;
}

/// A path of CartPendulumVector's `randomize` resolved once: which number, of which link (0 for
/// the others). The paths are number_field's (model/description.hpp), every one of which leaves
/// the model's flags as they are (envs.py checks the paths first, with its own messages).
struct FieldRef {
  enum Kind {
    gravity,
    coulomb_velocity,
    cart_mass,
    cart_damping,
    cart_coulomb,
    mass,
    length,
    com,
    inertia,
    damping,
    coulomb,
    weight_mass,
    weight_position
  } kind;
  std::size_t link = 0;
};

/// The FieldRef of a path number_field accepts.
FieldRef resolve_field(const Description& d, const std::string& path) {
  Description probe = d;
  const double* p = number_field(probe, path);
  if (!p) fail("randomize", "'" + path + "' is not a field that can be randomized");
  static const std::pair<const char*, FieldRef::Kind> top[] = {
      {"gravity", FieldRef::gravity},
      {"coulomb_velocity", FieldRef::coulomb_velocity},
      {"cart.mass", FieldRef::cart_mass},
      {"cart.damping", FieldRef::cart_damping},
      {"cart.coulomb", FieldRef::cart_coulomb}};
  for (const auto& t : top)
    if (path == t.first) return {t.second, 0};
  static const std::pair<const char*, FieldRef::Kind> link[] = {
      {"mass", FieldRef::mass},
      {"length", FieldRef::length},
      {"com", FieldRef::com},
      {"inertia", FieldRef::inertia},
      {"damping", FieldRef::damping},
      {"coulomb", FieldRef::coulomb},
      {"weight.mass", FieldRef::weight_mass},
      {"weight.position", FieldRef::weight_position}};
  const std::size_t dot = path.find('.', 6);
  const std::size_t i = static_cast<std::size_t>(std::stoul(path.substr(6, dot - 6))) - 1;
  for (const auto& t : link)
    if (path.compare(dot + 1, std::string::npos, t.first) == 0) return {t.second, i};
  fail("randomize", "'" + path + "' is not a field that can be randomized");
}

/// Sets the number f of d to x.
void set_field(Description& d, const FieldRef& f, double x) {
  switch (f.kind) {
    case FieldRef::gravity:
      d.gravity = x;
      return;
    case FieldRef::coulomb_velocity:
      d.coulomb_velocity = x;
      return;
    case FieldRef::cart_mass:
      d.cart.mass = x;
      return;
    case FieldRef::cart_damping:
      d.cart.damping = x;
      return;
    case FieldRef::cart_coulomb:
      d.cart.coulomb = x;
      return;
    default:
      break;
  }
  LinkSpec& l = d.links[f.link];
  switch (f.kind) {
    case FieldRef::mass:
      l.mass = x;
      return;
    case FieldRef::length:
      l.length = x;
      return;
    case FieldRef::com:
      l.com = x;
      return;
    case FieldRef::inertia:
      l.inertia = x;
      return;
    case FieldRef::damping:
      l.damping = x;
      return;
    case FieldRef::coulomb:
      l.coulomb = x;
      return;
    case FieldRef::weight_mass:
      l.weight.mass = x;
      return;
    default:
      l.weight.position = x;
      return;
  }
}

/// Per-part workspaces of the model's size.
struct Workspaces {
  std::vector<StepData<double, 1>> one;
  std::vector<StepData<double, 2>> two;
  std::vector<StepData<double>> any;
  template <int N>
  StepData<double, N>& get(int part) {
    if constexpr (N == 1)
      return one[static_cast<std::size_t>(part)];
    else if constexpr (N == 2)
      return two[static_cast<std::size_t>(part)];
    else
      return any[static_cast<std::size_t>(part)];
  }
};

/// CartPendulumVector's state and step (python/ipend/envs.py keeps the spaces, the random
/// generator and the start states): the rows z, the steps since each copy's reset, and which
/// copies reset at the next step (Gymnasium's next-step autoreset).
class VectorEnvCore {
 public:
  VectorEnvCore(py::object model, py::ssize_t num_envs, EnvParams ep, bool discrete,
                double force_mag, std::int64_t max_episode_steps, py::handle threads)
      : model_obj_(std::move(model)),
        model_(model_obj_.cast<const PyModel&>()),
        num_envs_(num_envs),
        nz_(2 * model_.model.nv()),
        ep_(std::move(ep)),
        discrete_(discrete),
        force_mag_(force_mag),
        max_episode_steps_(max_episode_steps),
        parts_(worker_count(threads, num_envs)),
        z_(static_cast<std::size_t>(num_envs * nz_)),
        steps_(static_cast<std::size_t>(num_envs)),
        fresh_row_(static_cast<std::size_t>(num_envs), -1),
        autoreset_(static_cast<std::size_t>(num_envs)) {
    for (int t = 0; t < parts_; ++t) {
      if (model_.fixed1)
        ws_.one.emplace_back(*model_.fixed1);
      else if (model_.fixed2)
        ws_.two.emplace_back(*model_.fixed2);
      else
        ws_.any.emplace_back(model_.model);
    }
  }

  /// Every copy starts at states (num_envs, 2n+2); returns the observations.
  py::array_t<double> reset(py::handle states) {
    const ArrayArg s("states", states, {num_envs_, nz_});
    std::memcpy(z_.data(), s.data(), z_.size() * sizeof(double));
    std::fill(steps_.begin(), steps_.end(), 0);
    std::fill(autoreset_.begin(), autoreset_.end(), false);
    pending_ = 0;
    return observations();
  }

  /// Copies rows (k,) start at states (k, 2n+2), their step counts at 0 and no autoreset
  /// pending; the other copies are left as they are (reset's reset_mask). Returns the
  /// observations of every copy.
  py::array_t<double> reset_rows(py::handle rows, py::handle states) {
    const ArrayArg s("states", states, {-1, nz_});
    const std::vector<std::int64_t> r = copy_rows(rows, s.rows());
    for (std::size_t k = 0; k < r.size(); ++k) {
      const std::size_t i = static_cast<std::size_t>(r[k]);
      std::memcpy(&z_[i * static_cast<std::size_t>(nz_)],
                  s.data() + k * static_cast<std::size_t>(nz_),
                  static_cast<std::size_t>(nz_) * sizeof(double));
      steps_[i] = 0;
      autoreset_[i] = false;
    }
    pending_ = 0;
    for (char a : autoreset_) pending_ += a;
    return observations();
  }

  /// The copies that reset at the next step.
  py::ssize_t pending() const { return pending_; }

  /// Which copies those are, in row order (the order of step's fresh rows).
  py::array_t<std::int64_t> pending_rows() const {
    py::array_t<std::int64_t> out(pending_);
    std::int64_t* o = out.mutable_data();
    for (py::ssize_t i = 0; i < num_envs_; ++i)
      if (autoreset_[static_cast<std::size_t>(i)]) *o++ = i;
    return out;
  }

  /// Each copy gets a model of its own, the base model with the numbers at `fields` (paths of
  /// number_field) replaced by set_parameters. Returns the base model's values of the
  /// fields (the factors multiply these). Every copy starts with the base model.
  py::array_t<double> randomize(const std::vector<std::string>& fields) {
    const Description& base = model_.model.description();
    std::vector<double> values;
    for (const std::string& f : fields) {
      Description d = base;
      const double* p = number_field(d, f);
      if (!p) fail("randomize", "'" + f + "' is not a field that can be randomized");
      values.push_back(*p);
    }
    fields_ = fields;
    refs_.clear();
    for (const std::string& f : fields) refs_.push_back(resolve_field(base, f));
    const std::size_t nf = fields.size();
    values_.assign(nf * static_cast<std::size_t>(num_envs_), 0.0);
    for (std::size_t f = 0; f < nf; ++f)
      std::fill_n(
          values_.begin() + static_cast<std::ptrdiff_t>(f * static_cast<std::size_t>(num_envs_)),
          num_envs_, values[f]);
    if (model_.fixed1)
      rows1_.emplace(*model_.fixed1, num_envs_);
    else if (model_.fixed2)
      rows2_.emplace(*model_.fixed2, num_envs_);
    else
      rows_any_.emplace(model_.model, num_envs_);
    return vector_out(values.data(), static_cast<int>(values.size()));
  }

  /// Copies `rows` (k,) take the models whose randomized fields have `values` (k, fields):
  /// all of them, or, when one is not a valid model, none (InvalidArgument naming the copy, the
  /// fields and their values).
  void set_parameters(py::handle rows, py::handle values) {
    const ArrayArg v("values", values, {-1, static_cast<py::ssize_t>(fields_.size())});
    std::vector<std::int64_t> r = copy_rows(rows, v.rows());
    set_rows(r.data(), v.rows(), v.data());
  }

  /// The randomized fields' values of every copy, (fields, num_envs).
  py::array_t<double> parameters() const {
    py::array_t<double> out({static_cast<py::ssize_t>(fields_.size()), num_envs_});
    std::memcpy(out.mutable_data(), values_.data(), values_.size() * sizeof(double));
    return out;
  }

  /// One step of every copy: (observations, rewards, terminated, truncated). The copies that
  /// ended at the last step start from fresh (pending() rows, in row order) instead, with
  /// reward 0 and terminated = truncated = False.
  py::tuple step(py::handle actions, py::handle fresh, py::handle fresh_values) {
    std::vector<double> u = env_inputs(actions, discrete_, force_mag_, num_envs_);
    if (pending_ > 0) {
      const ArrayArg f("fresh", fresh, {pending_, nz_});
      if (!fields_.empty()) {
        // The resetting copies' new models, before anything else changes (a bad draw leaves
        // the environment as it was).
        const ArrayArg fv("fresh_values", fresh_values,
                          {pending_, static_cast<py::ssize_t>(fields_.size())});
        std::vector<std::int64_t> rows;
        for (py::ssize_t i = 0; i < num_envs_; ++i)
          if (autoreset_[static_cast<std::size_t>(i)]) rows.push_back(i);
        set_rows(rows.data(), pending_, fv.data());
      }
      place_fresh(f.data());
    }
    py::array_t<double> obs({num_envs_, static_cast<py::ssize_t>(nz_)});
    py::array_t<double> reward(num_envs_);
    py::array_t<bool> terminated(num_envs_), truncated(num_envs_);
    double* o = obs.mutable_data();
    double* r = reward.mutable_data();
    bool *te = terminated.mutable_data(), *tr = truncated.mutable_data();
    {
      py::gil_scoped_release release;
      const auto body = [&](const auto& models, auto links) {
        constexpr int N = decltype(links)::value;
        run_rows(num_envs_, parts_, [&](int part, py::ssize_t b, py::ssize_t e) {
          env_rows(models, ws_.get<N>(part), ep_, z_.data(), u.data(), te, b, e);
          finish_rows(o, r, te, tr, b, e);
        });
      };
      if (rows1_)
        body(*rows1_, std::integral_constant<int, 1>());
      else if (rows2_)
        body(*rows2_, std::integral_constant<int, 2>());
      else if (rows_any_)
        body(*rows_any_, std::integral_constant<int, Eigen::Dynamic>());
      else
        dispatch(model_, [&](const auto& mod) {
          body(mod, std::integral_constant<int, std::decay_t<decltype(mod)>::Links>());
        });
    }
    pending_ = 0;
    for (py::ssize_t i = 0; i < num_envs_; ++i) pending_ += autoreset_[static_cast<std::size_t>(i)];
    return py::make_tuple(obs, reward, terminated, truncated);
  }

  /// A copy of the rows z (num_envs, 2n+2).
  py::array_t<double> observations() const {
    py::array_t<double> obs({num_envs_, static_cast<py::ssize_t>(nz_)});
    std::memcpy(obs.mutable_data(), z_.data(), z_.size() * sizeof(double));
    return obs;
  }

 private:
  /// The fresh states of the rows to reset (kept in fresh_, and which one in fresh_row_;
  /// fresh_row_[i] = −1 for the other rows). finish_rows alone puts them into z_, after the
  /// step: the physics step of such a row (of its ended state) is discarded there.
  void place_fresh(const double* f) {
    fresh_.assign(f, f + pending_ * nz_);
    std::int64_t k = 0;
    for (py::ssize_t i = 0; i < num_envs_; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      fresh_row_[s] = autoreset_[s] ? k++ : -1;
      // A resetting copy whose ended state is not finite (it diverged) is stepped (the step
      // that finish_rows discards) from zeros: step_rows would refuse the non-finite state.
      double* ended = &z_[s * static_cast<std::size_t>(nz_)];
      if (fresh_row_[s] >= 0 && !finite_row(ended, nz_)) std::fill_n(ended, nz_, 0.0);
    }
  }

  /// rows[k] ∈ [0, num_envs) for k < count, as int64, from a Python array.
  std::vector<std::int64_t> copy_rows(py::handle rows, py::ssize_t count) const {
    const ArrayArg ra("rows", rows, {count});
    std::vector<std::int64_t> r(static_cast<std::size_t>(count));
    for (py::ssize_t k = 0; k < count; ++k) {
      const double x = ra.data()[k];
      if (!(x >= 0 && x < static_cast<double>(num_envs_) && x == std::floor(x)))
        fail("rows", "must be copy indices in [0, " + std::to_string(num_envs_) + "), got " +
                         format_number(x));
      r[static_cast<std::size_t>(k)] = static_cast<std::int64_t>(x);
    }
    return r;
  }

  /// The models of copies rows[k] from values (count, fields), all built before any is set.
  void set_rows(const std::int64_t* rows, py::ssize_t count, const double* values) {
    if (rows1_)
      set_rows_of(*rows1_, rows, count, values);
    else if (rows2_)
      set_rows_of(*rows2_, rows, count, values);
    else
      set_rows_of(*rows_any_, rows, count, values);
  }

  template <int N>
  void set_rows_of(RowModels<N>& models, const std::int64_t* rows, py::ssize_t count,
                   const double* values) {
    const std::size_t nf = fields_.size();
    const Description& base = model_.model.description();
    // All the models are built (validated) before any is set: a bad draw changes nothing.
    // Building one costs ~0.45 us, most of it validate()'s field names (docs/PYTHON.md).
    std::vector<Model<double, N>> built;
    built.reserve(static_cast<std::size_t>(count));
    Description d = base;
    for (py::ssize_t k = 0; k < count; ++k) {
      const double* v = values + static_cast<std::size_t>(k) * nf;
      for (std::size_t f = 0; f < nf; ++f) set_field(d, refs_[f], v[f]);
      try {
        built.emplace_back(d);
      } catch (const InvalidArgument& err) {
        std::string drawn;
        for (std::size_t f = 0; f < nf; ++f)
          drawn += (f ? ", " : "") + fields_[f] + " = " + format_number(v[f]);
        fail("randomize", "copy " + std::to_string(rows[k]) + " drew " + drawn +
                              ", which is not a valid model: " + err.what());
      }
    }
    for (py::ssize_t k = 0; k < count; ++k) {
      models.set(rows[k], std::move(built[static_cast<std::size_t>(k)]));
      for (std::size_t f = 0; f < nf; ++f)
        values_[f * static_cast<std::size_t>(num_envs_) + static_cast<std::size_t>(rows[k])] =
            values[static_cast<std::size_t>(k) * nf + f];
    }
  }

  /// After the physics step of rows [b, e): a reset copy returns its start state (not a step
  /// from it) with reward 0 and neither flag; the others count the step and truncate at
  /// max_episode_steps. Observations are copied out.
  void finish_rows(double* o, double* r, bool* te, bool* tr, py::ssize_t b, py::ssize_t e) {
    for (py::ssize_t i = b; i < e; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      if (pending_ > 0 && fresh_row_[s] >= 0) {
        std::memcpy(&z_[s * static_cast<std::size_t>(nz_)],
                    &fresh_[static_cast<std::size_t>(fresh_row_[s] * nz_)],
                    static_cast<std::size_t>(nz_) * sizeof(double));
        steps_[s] = 0;
        te[i] = tr[i] = false;
        r[i] = 0.0;
      } else {
        ++steps_[s];
        tr[i] = max_episode_steps_ > 0 && steps_[s] >= max_episode_steps_;
        r[i] = 1.0;
      }
      autoreset_[s] = te[i] || tr[i];
    }
    std::memcpy(o + b * nz_, &z_[static_cast<std::size_t>(b * nz_)],
                static_cast<std::size_t>((e - b) * nz_) * sizeof(double));
  }

  py::object model_obj_;  ///< keeps the Python Model alive
  const PyModel& model_;
  py::ssize_t num_envs_;
  int nz_;
  EnvParams ep_;
  bool discrete_;
  double force_mag_;
  std::int64_t max_episode_steps_;  ///< ≤ 0: never truncate
  int parts_;
  Workspaces ws_;
  std::vector<double> z_, fresh_;
  std::vector<std::int64_t> steps_, fresh_row_;
  std::vector<char> autoreset_;  ///< not vector<bool>: parts write neighbouring entries
  py::ssize_t pending_ = 0;
  // Randomized models (randomize()): the field paths, their values (field-major, fields ×
  // num_envs) and each copy's model, in the model's size.
  std::vector<std::string> fields_;
  std::vector<FieldRef> refs_;
  std::vector<double> values_;
  std::optional<RowModels<1>> rows1_;
  std::optional<RowModels<2>> rows2_;
  std::optional<RowModels<Eigen::Dynamic>> rows_any_;
};

/// A writable float64 C-contiguous array of the given shape (the environments' own state).
double* writable(const char* name, py::array& a, std::initializer_list<py::ssize_t> shape) {
  if (!py::isinstance<py::array_t<double>>(a) || !(a.flags() & py::array::c_style) ||
      !a.writeable())
    fail(name, "expected a writable C-contiguous float64 array");
  ArrayArg check(name, a, shape);
  return static_cast<double*>(a.mutable_data());
}

}  // namespace

void bind_batch(py::module_& m, py::class_<PyModel>& model) {
  model.def(
      "forward_dynamics_batch",
      [](const PyModel& p, py::handle q, py::handle v, py::handle u, py::handle threads) {
        const int nv = p.model.nv();
        const ArrayArg qa("q", q, {-1, nv});
        const py::ssize_t rows = qa.rows();
        const ArrayArg va("v", v, {rows, nv}), ua("u", u, {rows});
        py::array_t<double> out({rows, static_cast<py::ssize_t>(nv)});
        double* o = out.mutable_data();
        const double *Q = qa.data(), *V = va.data(), *U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        dispatch(p, [&](const auto& mod) {
          using M = std::decay_t<decltype(mod)>;
          using Vec = typename Data<double, M::Links>::VectorV;
          run_rows(rows, workers, [&](int, py::ssize_t b, py::ssize_t e) {
            Data<double, M::Links> data(mod);
            for (py::ssize_t i = b; i < e; ++i) {
              try {
                const Vec& qdd = forward_dynamics(mod, data, Eigen::Map<const Vec>(Q + i * nv, nv),
                                                  Eigen::Map<const Vec>(V + i * nv, nv), U[i]);
                require_finite_result("qdd", qdd);
                Eigen::Map<Vec>(o + i * nv, nv) = qdd;
              } catch (const InvalidArgument& err) {
                fail_row(i, err);
              }
            }
          });
        });
        return out;
      },
      py::arg("q"), py::arg("v"), py::arg("u"), py::arg("threads") = py::int_(0),
      "q̈ for every row of q, v (B, n+1) and u (B,), in C++ without the GIL.");

  model.def(
      "step_batch",
      [](const PyModel& p, py::handle z, py::handle u, py::handle dt, py::handle method,
         py::handle threads) {
        const int nz = 2 * p.model.nv();
        const double h = scalar_arg("dt", dt);
        const StepMethod me =
            method_is_rk4(method) ? StepMethod::rk4 : StepMethod::semi_implicit_euler;
        if (!(h > 0 && std::isfinite(h)))
          fail("dt", "must be > 0 and finite, got " + format_number(h));
        const ArrayArg za("z", z, {-1, nz});
        const py::ssize_t rows = za.rows();
        const ArrayArg ua("u", u, {rows});
        py::array_t<double> out({rows, static_cast<py::ssize_t>(nz)});
        double* o = out.mutable_data();
        std::memcpy(o, za.data(), static_cast<std::size_t>(rows * nz) * sizeof(double));
        const double *Z = za.data(), *U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        step_parts(p, rows, workers, [&](const auto& mod, auto& sd, py::ssize_t b, py::ssize_t e) {
          // Rows [b, done) are stepped: all of them, or those before the row step_rows refused
          // (the first one whose z or u is not finite, the only errors it raises).
          py::ssize_t done = e;
          std::exception_ptr refused;
          try {
            step_rows(mod, sd, o, U, b, e, h, 1, me);
          } catch (const InvalidArgument&) {
            refused = std::current_exception();
            done = b;
            while (done < e && finite_row(Z + done * nz, nz) && std::isfinite(U[done])) ++done;
          }
          for (py::ssize_t i = b; i < done; ++i)
            if (!finite_row(o + i * nz, nz))
              throw InvalidArgument("row " + std::to_string(i) + ": " +
                                    result_message("z+", kStateForceOrDt));
          if (refused) std::rethrow_exception(refused);
        });
        return out;
      },
      py::arg("z"), py::arg("u"), py::arg("dt"), py::arg("method") = "rk4",
      py::arg("threads") = py::int_(0),
      "One RK4 or semi-implicit Euler step of every row of z (B, 2n+2) under u (B,).");

  m.def(
      "_env_step",
      [](const PyModel& p, py::array z, py::handle u, py::array terminated, double dt, int substeps,
         const std::string& method, double x_threshold, double theta_threshold, py::handle q_up,
         py::handle threads) {
        const int nv = p.model.nv(), nz = 2 * nv;
        double* Z = writable("z", z, {-1, nz});
        const py::ssize_t rows = z.shape(0);
        const ArrayArg ua("u", u, {rows}), up("q_up", q_up, {nv});
        if (!py::isinstance<py::array_t<bool>>(terminated) || terminated.ndim() != 1 ||
            terminated.shape(0) != rows || !terminated.writeable() ||
            !(terminated.flags() & py::array::c_style))
          fail("terminated", "expected a writable bool array of shape (B,)");
        bool* T = static_cast<bool*>(terminated.mutable_data());
        const EnvParams ep =
            env_params(dt, substeps, method, x_threshold, theta_threshold, up.data(), nv);
        const double* U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        step_parts(p, rows, workers, [&](const auto& mod, auto& sd, py::ssize_t b, py::ssize_t e) {
          env_rows(mod, sd, ep, Z, U, T, b, e);
        });
      },
      py::arg("model"), py::arg("z"), py::arg("u"), py::arg("terminated"), py::arg("dt"),
      py::arg("substeps"), py::arg("method"), py::arg("x_threshold"), py::arg("theta_threshold"),
      py::arg("q_up"), py::arg("threads"));

  py::class_<VectorEnvCore>(m, "_VectorEnvCore")
      .def(py::init([](py::object model, py::ssize_t num_envs, double dt, int substeps,
                       const std::string& method, bool discrete, double force_mag,
                       double x_threshold, double theta_threshold, py::handle q_up,
                       std::int64_t max_episode_steps, py::handle threads) {
             if (num_envs < 1) fail("num_envs", "must be >= 1, got " + std::to_string(num_envs));
             const PyModel& p = model.cast<const PyModel&>();
             const int nv = p.model.nv();
             // The state array (num_envs, 2 nv) must have a size that fits in memory at all.
             if (num_envs > std::numeric_limits<py::ssize_t>::max() / (16 * nv))
               throw std::bad_alloc();
             const ArrayArg up("q_up", q_up, {nv});
             EnvParams ep =
                 env_params(dt, substeps, method, x_threshold, theta_threshold, up.data(), nv);
             return new VectorEnvCore(std::move(model), num_envs, std::move(ep), discrete,
                                      force_mag, max_episode_steps, threads);
           }),
           py::arg("model"), py::arg("num_envs"), py::arg("dt"), py::arg("substeps"),
           py::arg("method"), py::arg("discrete"), py::arg("force_mag"), py::arg("x_threshold"),
           py::arg("theta_threshold"), py::arg("q_up"), py::arg("max_episode_steps"),
           py::arg("threads"))
      .def("reset", &VectorEnvCore::reset, py::arg("states"))
      .def("step", &VectorEnvCore::step, py::arg("actions"), py::arg("fresh"),
           py::arg("fresh_values") = py::none())
      .def("randomize", &VectorEnvCore::randomize, py::arg("fields"))
      .def("set_parameters", &VectorEnvCore::set_parameters, py::arg("rows"), py::arg("values"))
      .def("parameters", &VectorEnvCore::parameters)
      .def_property_readonly("pending", &VectorEnvCore::pending)
      .def("pending_rows", &VectorEnvCore::pending_rows)
      .def("reset_rows", &VectorEnvCore::reset_rows, py::arg("rows"), py::arg("states"))
      .def("observations", &VectorEnvCore::observations);

  m.def(
      "_cartpole_step",
      [](py::handle state, double force, bool euler) {
        // Gymnasium's CartPole-v1 (gymnasium/envs/classic_control/cartpole.py), the same
        // operations in the same order: state (x, ẋ, θ, θ̇), θ clockwise from up.
        const ArrayArg s("state", state, {4});
        const double gravity = 9.8, masscart = 1.0, masspole = 0.1;
        const double total_mass = masspole + masscart;
        const double length = 0.5;
        const double polemass_length = masspole * length;
        const double tau = 0.02;
        double x = s.data()[0], x_dot = s.data()[1], theta = s.data()[2], theta_dot = s.data()[3];
        const double costheta = std::cos(theta), sintheta = std::sin(theta);
        const double temp =
            (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass;
        const double thetaacc =
            (gravity * sintheta - costheta * temp) /
            (length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass));
        const double xacc = temp - polemass_length * thetaacc * costheta / total_mass;
        if (euler) {
          x = x + tau * x_dot;
          x_dot = x_dot + tau * xacc;
          theta = theta + tau * theta_dot;
          theta_dot = theta_dot + tau * thetaacc;
        } else {
          x_dot = x_dot + tau * xacc;
          x = x + tau * x_dot;
          theta_dot = theta_dot + tau * thetaacc;
          theta = theta + tau * theta_dot;
        }
        const double next[4] = {x, x_dot, theta, theta_dot};
        const double theta_threshold = 12 * 2 * EIGEN_PI / 360, x_threshold = 2.4;
        const bool terminated = x < -x_threshold || x > x_threshold || theta < -theta_threshold ||
                                theta > theta_threshold;
        return py::make_tuple(vector_out(next, 4), terminated);
      },
      py::arg("state"), py::arg("force"), py::arg("euler") = true);
}

}  // namespace ipend::python
