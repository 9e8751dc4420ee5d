// SPDX-License-Identifier: MIT
// The extension ipend._ipend: the model, its one-state functions, model files, simulation and
// control design (docs/PYTHON.md). The batched kernels and environment cores are in batch.cpp.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <ipend/control/lqr.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/control/trajectory_optimization.hpp>
#include <ipend/io/equations.hpp>
#include <ipend/io/json.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/integration/simulate.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common.hpp"
#include "identify.hpp"

namespace ipend::python {
namespace {

using VecMap = Eigen::Map<const Eigen::VectorXd>;

/// A (k, 2) array of points from the columns of a 2 × k matrix.
template <typename Derived>
py::array_t<double> points_out(const Eigen::MatrixBase<Derived>& m) {
  return matrix_out(m.transpose());
}

py::array_t<std::complex<double>> complex_out(const VectorXc<double>& v) {
  py::array_t<std::complex<double>> out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out.mutable_data()[i] = v(i);
  return out;
}

Eigen::MatrixXd matrix_arg(const char* name, py::handle obj) {
  const ArrayArg a(name, obj, {-1, -1});
  Eigen::MatrixXd m(a.size(0), a.size(1));
  m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.data(), a.size(0), a.size(1));
  return m;
}

py::dict lqr_out(const Lqr<double>& l) {
  py::dict d;
  d["K"] = matrix_out(l.K);
  d["X"] = matrix_out(l.X);
  d["closed_loop_eigenvalues"] = complex_out(l.closed_loop_eigenvalues);
  d["residual"] = l.residual;
  return d;
}

py::dict equilibrium_out(const Equilibrium<double>& e) {
  py::dict d;
  d["name"] = e.name;
  d["up"] = e.up;
  d["q"] = vector_out(e.q.data(), e.q.size());
  d["eigenvalues"] = complex_out(e.eigenvalues);
  d["unstable_modes"] = e.unstable_modes;
  d["marginal_modes"] = e.marginal_modes;
  d["stable"] = e.stable;
  d["tolerance"] = e.tolerance;
  return d;
}

py::dict rank_test_out(const RankTest<double>& r) {
  py::dict d;
  d["full"] = r.full;
  d["rank"] = r.rank;
  d["size"] = r.size;
  d["singular_values"] = vector_out(r.singular_values.data(), r.singular_values.size());
  d["mode_margins"] = vector_out(r.mode_margins.data(), r.mode_margins.size());
  d["eigenvalues"] = complex_out(r.eigenvalues);
  d["tolerance"] = r.tolerance;
  return d;
}

/// A plan as the dict ipend.read_plan gives too (t0, dt, u_max, maneuver_rows, z (rows, 2n+2),
/// u (rows,), K (rows, 2n+2)), plus the optimizer's report.
py::dict plan_dict(const Plan& plan) {
  py::dict d = plan_arrays(plan);
  const TrajectoryResult& r = plan.optimization;
  d["cost"] = r.cost;
  d["iterations"] = r.iterations;
  d["outer_iterations"] = r.outer_iterations;
  d["converged"] = r.converged;
  d["final_state_error"] = r.final_state_error;
  d["constraint_violation"] = r.constraint_violation;
  // The multi-start's report (docs/SWINGUP.md): every start in order, and the plan's.
  py::list starts;
  for (const StartReport& st : plan.starts) {
    py::dict e;
    e["name"] = st.name;
    e["converged"] = st.converged;
    e["over_budget"] = st.over_budget;
    e["iterations"] = st.iterations;
    e["cost"] = st.cost;
    e["final_state_error"] = st.final_state_error;
    starts.append(e);
  }
  d["starts"] = starts;
  d["winning_start"] = plan.winning_start;
  return d;
}

/// A rest state z = (q, 0) from an equilibrium name ("downward", "upright", "up-down", …).
Eigen::VectorXd rest_state(const Model<double>& model, const char* argument, py::handle name) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * model.nv());
  z.head(model.nv()) = equilibrium_state(
      model, parse_equilibrium_name(string_arg(argument, name), model.links(), argument));
  return z;
}

py::dict plan_trajectory_py(const PyModel& p, py::handle t_final, py::handle dt, py::handle u_max,
                            py::handle x_max, py::handle start, py::handle target,
                            py::handle hold, py::handle margin, py::handle max_iterations) {
  TrajectoryProblem problem;
  problem.z_initial = rest_state(p.model, "start", start);
  problem.z_target = rest_state(p.model, "target", target);
  problem.t_final = scalar_arg("t_final", t_final);
  problem.dt = scalar_arg("dt", dt);
  problem.u_max = scalar_arg("u_max", u_max);
  problem.x_max = x_max.is_none() ? std::numeric_limits<double>::infinity()
                                  : scalar_arg("x_max", x_max);
  TrajectoryOptions o;
  o.margin = scalar_arg("margin", margin);
  o.max_iterations = static_cast<int>(std::min<long long>(
      integer_arg("max_iterations", max_iterations, 1), std::numeric_limits<int>::max()));
  const double h = scalar_arg("hold", hold);
  Plan plan;
  {
    py::gil_scoped_release release;  // touches no Python object
    try {
      plan = plan_trajectory(p.model, problem, o, h);
    } catch (const InvalidArgument& e) {
      // The library's fields as the arguments: "z_target[0]: …" is the target's cart position.
      const std::string what = e.what();
      if (what.rfind("z_target[0]", 0) == 0) throw InvalidArgument("target" + what.substr(11));
      throw;
    }
  }
  return plan_dict(plan);
}

/// Throws unless x is finite, naming the result and its cause: `cause` (the state or force, …),
/// or the model when its own terms overflow at q, as the CLI says (src/commands.hpp): M(q) and
/// the gravity forces depend on the state only through sin and cos of the angles, so a model of
/// masses and lengths near 1e300 overflows at every state. One pass over x when it is finite.
template <typename Derived>
void require_finite_at(const PyModel& p, const double* q, const char* name,
                       const Eigen::DenseBase<Derived>& x, const char* cause = kStateOrForce) {
  if (x.allFinite()) return;
  Data<double> data(p.model);
  const VecMap qq(q, p.model.nv());
  if (!mass_matrix(p.model, data, qq).allFinite() || !gravity_forces(p.model, data, qq).allFinite())
    throw InvalidArgument(std::string("the result ") + name +
                          " is not finite: the model's masses, lengths or inertias are too large "
                          "for double precision (M(q) or the gravity forces overflow)");
  result_error(name, cause);
}

/// A RuntimeWarning when M(q) is ill-conditioned at q (docs/PYTHON.md), attributed to the caller
/// `stacklevel` frames up: one comparison for a model that cannot be (may_be_ill_conditioned), so
/// the one-state calls stay as fast, else the O(n) estimate.
void warn_if_ill_conditioned(const Model<double>& model, const double* q, int stacklevel = 1) {
  if (!may_be_ill_conditioned(model)) return;
  const double k = mass_matrix_condition_estimate(model, VecMap(q, model.nv()));
  if (k > mass_matrix_condition_threshold &&
      PyErr_WarnEx(PyExc_RuntimeWarning, ill_conditioned_message(k).c_str(), stacklevel) < 0)
    throw py::error_already_set();
}

/// The input of ipend.simulate: at most one of the keyword forms (docs/PYTHON.md).
InputSignal input_signal(const py::dict& kw) {
  std::vector<std::string> given;
  for (const char* k : {"pulse", "step", "sine", "table", "held", "controller"})
    if (kw.contains(k) && !kw[k].is_none()) given.emplace_back(k);
  if (given.size() > 1)
    fail("input", "give at most one of pulse, step, sine, table, held, controller; got " +
                      given[0] + " and " + given[1]);
  if (given.empty()) return InputSignal::zero();
  const std::string& k = given[0];
  const py::handle v = kw[k.c_str()];
  if (k == "controller") {
    py::function f = py::reinterpret_borrow<py::function>(v);
    if (!PyCallable_Check(v.ptr())) fail("controller", "must be callable as controller(t, z)");
    return InputSignal([f](double t, const StateRef& z) {
      py::gil_scoped_acquire gil;
      return scalar_arg("controller(t, z)", f(t, vector_out(z.data(), z.size())));
    });
  }
  if (k == "table" || k == "held") {
    if (!(PyTuple_Check(v.ptr()) || PyList_Check(v.ptr())) || py::len(v) != 2)
      fail(k, "expected (times, values), got " + shown(v));
    const py::sequence tv = py::reinterpret_borrow<py::sequence>(v);
    const ArrayArg t((k + ".times").c_str(), tv[0], {-1}), u((k + ".values").c_str(), tv[1], {-1});
    std::vector<double> times(t.data(), t.data() + t.rows()), values(u.data(), u.data() + u.rows());
    return k == "table" ? InputSignal::table(times, values) : InputSignal::held(times, values);
  }
  const ArrayArg a(k.c_str(), v, {-1});
  const double* p = a.data();
  const py::ssize_t n = a.rows();
  if (k == "pulse") {
    if (n != 3) fail("pulse", "expected (amplitude, t_start, t_end)");
    return InputSignal::pulse(p[0], p[1], p[2]);
  }
  if (k == "step") {
    if (n != 2) fail("step", "expected (amplitude, t0)");
    return InputSignal::step(p[0], p[1]);
  }
  if (n != 2 && n != 3) fail("sine", "expected (amplitude, freq_hz[, phase])");
  return InputSignal::sine(p[0], p[1], n == 3 ? p[2] : 0.0);
}

py::dict simulate_py(py::handle model_obj, py::handle t_end, py::handle q0, py::handle v0,
                     const py::kwargs& kw) {
  if (!py::isinstance<PyModel>(model_obj))
    fail("model", "expected an ipend.Model, got " + type_name(model_obj));
  const Model<double>& model = model_obj.cast<const PyModel&>().model;
  const int nv = model.nv();
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(2 * nv);
  if (!q0.is_none()) z0.head(nv) = VecMap(ArrayArg("q0", q0, {nv}).data(), nv);
  if (!v0.is_none()) z0.tail(nv) = VecMap(ArrayArg("v0", v0, {nv}).data(), nv);
  warn_if_ill_conditioned(model, z0.data(), 2);  // through ipend.simulate
  SimulationOptions o;
  o.t_end = scalar_arg("t_end", t_end);
  static const char* const known[] = {"t0",        "dt",           "stepper",   "rtol",      "atol",
                                      "step_size", "initial_step", "max_steps", "pulse",     "step",
                                      "sine",      "table",        "held",      "controller"};
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (!ok) fail(key, "unknown keyword argument of simulate");
  }
  const auto number = [&](const char* k, double& out) {
    if (kw.contains(k)) out = scalar_arg(k, kw[k]);
  };
  number("t0", o.t0);
  number("dt", o.dt);
  number("rtol", o.rtol);
  number("atol", o.atol);
  number("step_size", o.step);
  number("initial_step", o.initial_step);
  if (kw.contains("max_steps"))
    o.max_steps = static_cast<std::size_t>(integer_arg("max_steps", kw["max_steps"], 1));
  if (kw.contains("stepper")) o.stepper = parse_stepper(string_arg("stepper", kw["stepper"]));
  // Options that do not apply are errors, not ignored (as the CLI's --rtol with --stepper rk4).
  if (o.stepper == Stepper::rk4) {
    for (const char* k : {"rtol", "atol", "initial_step"})
      if (kw.contains(k))
        fail(k, "applies to the adaptive steppers (dopri5, bulirsch_stoer), not to stepper "
                "\"rk4\", whose fixed step is step_size");
  } else if (kw.contains("step_size")) {
    fail("step_size", std::string("is rk4's fixed step; stepper \"") + to_string(o.stepper) +
                          "\" chooses its own steps from rtol and atol");
  }
  const InputSignal input = input_signal(kw);
  const bool callback = kw.contains("controller") && !kw["controller"].is_none();
  std::vector<double> rows;  // per sample: t, z, force, kinetic, potential
  std::size_t count = 0;
  SimulationResult r;
  {
    // Without a Python controller nothing here touches Python: other threads may run.
    std::optional<py::gil_scoped_release> release;
    if (!callback) release.emplace();
    r = simulate(model, z0, input, o, [&](const Sample& s) {
      rows.push_back(s.t);
      rows.insert(rows.end(), s.z.data(), s.z.data() + s.z.size());
      rows.push_back(s.force);
      rows.push_back(s.kinetic);
      rows.push_back(s.potential);
      ++count;
    });
  }
  const std::size_t width = static_cast<std::size_t>(2 * nv + 4);
  const std::vector<std::string> names = csv_columns(model.links());
  py::dict out;
  for (std::size_t c = 0; c < width; ++c) {
    py::array_t<double> col(static_cast<py::ssize_t>(count));
    double* p = col.mutable_data();
    for (std::size_t k = 0; k < count; ++k) p[k] = rows[k * width + c];
    out[names[c].c_str()] = col;
  }
  py::array_t<double> z({static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(2 * nv)});
  for (std::size_t k = 0; k < count; ++k)
    std::memcpy(z.mutable_data() + k * (2 * nv), &rows[k * width + 1], 2 * nv * sizeof(double));
  out["z"] = z;
  out["stopped"] = r.stopped;
  out["steps"] = r.steps;
  out["evaluations"] = r.evaluations;
  return out;
}

PyModel from_json_text(const std::string& text) { return PyModel(parse_model(parse_json(text))); }

}  // namespace

int worker_count(py::handle threads, py::ssize_t rows) {
  const long long given = integer_arg("threads", threads, 0, " (0: every core)");
  const long long t = std::max<long long>(
      1, given == 0 ? static_cast<long long>(std::thread::hardware_concurrency()) : given);
  const long long most = std::max<long long>(1, rows / 64);
  return static_cast<int>(std::min(t, most));
}

}  // namespace ipend::python

PYBIND11_MODULE(_ipend, m) {
  namespace py = pybind11;
  using namespace ipend;
  using namespace ipend::python;
  m.doc() = "ipend: exact equations of motion of a cart carrying n pendulum links";
  py::register_exception<InvalidArgument>(m, "InvalidArgument", PyExc_ValueError);
  py::register_exception<SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  py::register_exception<TrajectoryError>(m, "TrajectoryError", PyExc_RuntimeError);
  m.def(
      "_empty", []() {}, "An empty function: the floor of the per-call overhead (bench/).");
  m.def(
      "_empty3", [](py::handle, py::handle, py::handle) {},
      "An empty function of three arguments (bench/).");

  py::class_<PyModel> model(m, "Model",
                            "A validated model of a cart with n links (docs/MODEL_FILES.md): "
                            "Model.from_file(path), Model.from_dict(d), ipend.models.load(name). "
                            "Immutable; its one-state calls share one workspace and hold the GIL.");
  model
      .def_static(
          "_from_file", [](const std::string& path) { return PyModel(load_model(path)); },
          py::arg("path"), "The model of a model file (C++ load_model); Model.from_file wraps it.")
      .def_static("_from_json", &from_json_text, py::arg("text"),
                  "The model of a model file's JSON text (docs/MODEL_FILES.md), validated.")
      .def(
          "_to_json", [](const PyModel& p) { return to_json(p.model.description()).dump(); },
          "Every field of the model as JSON text (Model.to_dict parses it).")
      .def_property_readonly("links", [](const PyModel& p) { return p.model.links(); }, "n, the number of links.")
      .def_property_readonly("nv", [](const PyModel& p) { return p.model.nv(); },
                             "n + 1, the number of coordinates q = (x, theta_1..theta_n).")
      .def_property_readonly("gravity", [](const PyModel& p) { return p.model.gravity(); },
                             "g [m/s^2].")
      .def_property_readonly("total_mass", [](const PyModel& p) { return p.model.total_mass(); },
                             "Cart, links and weights [kg].")
      .def_property_readonly("frame",
                             [](const PyModel& p) {
                               const Frame& f = p.model.description().frame;
                               return std::make_pair(std::string(to_string(f.reference)),
                                                     std::string(to_string(f.direction)));
                             },
                             "(reference, direction): ('top', 'cw'), … (docs/MODEL.md).")
      .def_property_readonly(
          "angles", [](const PyModel& p) { return to_string(p.model.description().angles); },
          "'absolute' or 'relative' angles.")
      .def_property_readonly(
          "friction", [](const PyModel& p) { return to_string(p.model.description().friction); },
          "'relative' or 'absolute' joint friction.")
      .def_property_readonly(
          "simplified", [](const PyModel& p) { return p.model.simplified(); },
          "True for the paper's simplified model (docs/MODEL.md §5).")
      .def_property_readonly(
          "input", [](const PyModel& p) { return to_string(p.model.input()); },
          "'force' (u = F [N]) or 'acceleration' (u = the cart's acceleration [m/s^2]).")
      .def_property_readonly(
          "lengths",
          [](const PyModel& p) { return vector_out(p.model.length().data() + 1, p.model.links()); },
          "The links' lengths L_1..L_n [m], shape (n,).")
      .def(
          "mass_matrix",
          [](PyModel& p, py::handle q) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            const Eigen::MatrixXd& M = mass_matrix(p.model, p.data, VecMap(qa.data(), nv));
            require_finite_at(p, qa.data(), "M", M);
            return matrix_out(M);
          },
          py::arg("q"),
          "mass_matrix(q) -> M: the joint-space inertia matrix M(q), shape (n+1, n+1) [kg, kg m, "
          "kg m^2]. q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,).\n"
          "Example: ipend.models.load('double').mass_matrix([0.0, 0.1, -0.05])")
      .def(
          "bias_forces",
          [](PyModel& p, py::handle q, py::handle v) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const Eigen::VectorXd& h =
                bias_forces(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv));
            require_finite_at(p, qa.data(), "h", h);
            return vector_out(h.data(), nv);
          },
          py::arg("q"), py::arg("v"),
          "bias_forces(q, v) -> h: the bias forces h(q, v) (Coriolis, centrifugal, gravity, "
          "friction) of M q'' + h = Q, shape (n+1,) [N, N m]. q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,); v: the rates "
          "[m/s, rad/s], shape (n+1,).\nExample: model.bias_forces(np.zeros(3), np.ones(3))")
      .def(
          "gravity_forces",
          [](PyModel& p, py::handle q) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            const Eigen::VectorXd& g = gravity_forces(p.model, p.data, VecMap(qa.data(), nv));
            require_finite_at(p, qa.data(), "g", g);
            return vector_out(g.data(), nv);
          },
          py::arg("q"),
          "gravity_forces(q) -> g: the gravity part of h at rest, shape (n+1,) [N, N m]. "
          "q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,).\nExample: model.gravity_forces([0.0, 0.1, -0.05])")
      .def(
          "forward_dynamics",
          [](PyModel& p, py::handle q, py::handle v, py::handle u) {
            const int nv = p.model.nv();
            const double uu = scalar_arg("u", u);
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const Eigen::VectorXd& qdd =
                forward_dynamics(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv), uu);
            warn_if_ill_conditioned(p.model, qa.data());
            require_finite_at(p, qa.data(), "qdd", qdd);
            return vector_out(qdd.data(), nv);
          },
          py::arg("q"), py::arg("v"), py::arg("u") = 0.0,
          "forward_dynamics(q, v, u=0) -> qdd: the accelerations q'' [m/s^2, rad/s^2], shape "
          "(n+1,), for the input u (the force F [N], or the cart acceleration [m/s^2] of an input: "
          "acceleration model). q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,); v: rates, shape (n+1,).\n"
          "Example: model.forward_dynamics([0.0, 0.1, -0.05], np.zeros(3), 1.0)")
      .def(
          "inverse_dynamics",
          [](PyModel& p, py::handle q, py::handle v, py::handle qdd) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv}), aa("qdd", qdd, {nv});
            const Eigen::VectorXd& Q = rnea(p.model, p.data, VecMap(qa.data(), nv),
                                            VecMap(va.data(), nv), VecMap(aa.data(), nv));
            require_finite_at(p, qa.data(), "Q", Q, kStateOrQdd);
            return vector_out(Q.data(), nv);
          },
          py::arg("q"), py::arg("v"), py::arg("qdd"),
          "inverse_dynamics(q, v, qdd) -> Q = M(q) qdd + h(q, v): the generalized forces [N, N m], "
          "shape (n+1,) (Q[0] the cart force; the joint entries are 0 on a real motion). "
          "q, v, qdd: shape (n+1,).\nExample: model.inverse_dynamics(q, v, model.forward_dynamics(q, v, 1.0))")
      .def(
          "energies",
          [](PyModel& p, py::handle q, py::handle v) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const double T =
                kinetic_energy(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv));
            const double V = potential_energy(p.model, p.data, VecMap(qa.data(), nv));
            require_finite_at(p, qa.data(), "energy", Eigen::Vector2d(T, V));
            return std::make_pair(T, V);
          },
          py::arg("q"), py::arg("v"),
          "energies(q, v) -> (kinetic, potential) [J]; the potential is 0 with every link's CoG at "
          "the pivot's height. q, v: shape (n+1,).\nExample: T, V = model.energies(q, v)")
      .def(
          "positions",
          [](PyModel& p, py::handle q) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            positions(p.model, p.data, VecMap(qa.data(), nv));
            py::dict d;
            d["pivots"] = points_out(p.data.pivots);
            d["cogs"] = points_out(p.data.cogs);
            d["weights"] = points_out(p.data.weights);
            return d;
          },
          py::arg("q"),
          "positions(q) -> dict: pivots (n+1, 2) from the cart's pivot to the tip, cogs (n, 2), "
          "weights (n, 2) (NaN where a link has no weight), (horizontal, vertical) [m]. "
          "q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,).\nExample: model.positions([0.0, 0.1, -0.05])['pivots'][-1]  # the tip")
      .def(
          "forward_dynamics_derivatives",
          [](PyModel& p, py::handle q, py::handle v, py::handle u) {
            const int nv = p.model.nv();
            const double uu = scalar_arg("u", u);
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            forward_dynamics_derivatives(p.model, p.data, VecMap(qa.data(), nv),
                                         VecMap(va.data(), nv), uu);
            warn_if_ill_conditioned(p.model, qa.data());
            require_finite_at(p, qa.data(), "qdd", p.data.qdd);
            require_finite_at(p, qa.data(), "dqdd_dq", p.data.dqdd_dq);
            require_finite_at(p, qa.data(), "dqdd_dv", p.data.dqdd_dv);
            require_finite_at(p, qa.data(), "dqdd_du", p.data.dqdd_du);
            return py::make_tuple(vector_out(p.data.qdd.data(), nv), matrix_out(p.data.dqdd_dq),
                                  matrix_out(p.data.dqdd_dv),
                                  vector_out(p.data.dqdd_du.data(), nv));
          },
          py::arg("q"), py::arg("v"), py::arg("u") = 0.0,
          "forward_dynamics_derivatives(q, v, u=0) -> (qdd, dqdd_dq, dqdd_dv, dqdd_du): q'' "
          "(n+1,) and its analytic derivatives, (n+1, n+1), (n+1, n+1), (n+1,) "
          "(docs/DERIVATIVES.md). q, v: shape (n+1,); u as forward_dynamics.\n"
          "Example: qdd, A_q, A_v, b = model.forward_dynamics_derivatives(q, v, 0.0)")
      .def(
          "inverse_dynamics_derivatives",
          [](PyModel& p, py::handle q, py::handle v, py::handle qdd) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv}), aa("qdd", qdd, {nv});
            rnea_derivatives(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv),
                             VecMap(aa.data(), nv));
            require_finite_at(p, qa.data(), "dtau_dq", p.data.dtau_dq, kStateOrQdd);
            require_finite_at(p, qa.data(), "dtau_dv", p.data.dtau_dv, kStateOrQdd);
            return py::make_tuple(matrix_out(p.data.dtau_dq), matrix_out(p.data.dtau_dv),
                                  matrix_out(p.data.M));
          },
          py::arg("q"), py::arg("v"), py::arg("qdd"),
          "inverse_dynamics_derivatives(q, v, qdd) -> (dtau_dq, dtau_dv, M): the derivatives of "
          "Q = M qdd + h, each (n+1, n+1), and M(q). q, v, qdd: shape (n+1,).\n"
          "Example: dq, dv, M = model.inverse_dynamics_derivatives(q, v, np.zeros(3))")
      .def(
          "step",
          [](PyModel& p, py::handle z, py::handle u, py::handle dt, py::handle method,
             py::handle jacobians) {
            const int nz = 2 * p.model.nv();
            const double uu = scalar_arg("u", u), h = scalar_arg("dt", dt);
            const ArrayArg za("z", z, {nz});
            const VecMap zz(za.data(), nz);
            const bool rk4 = method_is_rk4(method);
            if (!bool_arg("jacobians", jacobians)) {
              rk4 ? rk4_step(p.model, p.step, zz, uu, h)
                  : semi_implicit_euler_step(p.model, p.step, zz, uu, h);
              warn_if_ill_conditioned(p.model, za.data());
              require_finite_at(p, za.data(), "z+", p.step.next, kStateForceOrDt);
              return py::object(vector_out(p.step.next.data(), nz));
            }
            check_step_arguments(p.model, zz, uu, h);
            try {
              rk4 ? rk4_step_derivatives(p.model, p.step, zz, uu, h)
                  : semi_implicit_euler_step_derivatives(p.model, p.step, zz, uu, h);
            } catch (const InvalidArgument&) {
              // The arguments are finite (checked above): an intermediate state overflowed.
              result_error("z+", kStateForceOrDt);
            }
            warn_if_ill_conditioned(p.model, za.data());
            require_finite_at(p, za.data(), "z+", p.step.next, kStateForceOrDt);
            require_finite_at(p, za.data(), "A", p.step.A, kStateForceOrDt);
            require_finite_at(p, za.data(), "B", p.step.B, kStateForceOrDt);
            return py::object(py::make_tuple(vector_out(p.step.next.data(), nz),
                                             matrix_out(p.step.A),
                                             vector_out(p.step.B.data(), nz)));
          },
          py::arg("z"), py::arg("u"), py::arg("dt"), py::arg("method") = "rk4",
          py::arg("jacobians") = false,
          "step(z, u, dt, method='rk4', jacobians=False) -> z+: one discrete step of the state "
          "z = (q, v), shape (2n+2,), with the input u held over dt [s]: method 'rk4' or 'euler' "
          "(semi-implicit). With jacobians=True (z+, A = dz+/dz (2n+2, 2n+2), B = dz+/du "
          "(2n+2,)).\nExample: model.step(np.zeros(6), 1.0, 0.01)")
      .def(
          "linearize",
          [](const PyModel& p, py::handle q, py::handle v, py::handle u) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            const Eigen::VectorXd vv =
                v.is_none() ? Eigen::VectorXd::Zero(nv)
                            : Eigen::VectorXd(VecMap(ArrayArg("v", v, {nv}).data(), nv));
            const Linearization<double> lin =
                linearize(p.model, VecMap(qa.data(), nv), vv, scalar_arg("u", u));
            warn_if_ill_conditioned(p.model, qa.data());
            require_finite_at(p, qa.data(), "A", lin.A, kOperatingPoint);
            require_finite_at(p, qa.data(), "B", lin.B, kOperatingPoint);
            require_finite_at(p, qa.data(), "f", lin.f, kOperatingPoint);
            py::dict d;
            d["A"] = matrix_out(lin.A);
            d["B"] = matrix_out(lin.B);
            d["f"] = vector_out(lin.f.data(), lin.f.size());
            return d;
          },
          py::arg("q"), py::arg("v") = py::none(), py::arg("u") = 0.0,
          "linearize(q, v=None, u=0) -> dict A, B, f: the exact linearization z' ~ f + A (z - z*) + "
          "B (u - u*) about z* = (q, v) (v None: rest), A (2n+2, 2n+2) [1/s, 1/s^2], "
          "B (2n+2, 1), f = z'(z*, u*) (2n+2,) (0 at an equilibrium). q: positions (x [m], theta_1..theta_n [rad]), shape (n+1,); u: the "
          "input (N, or m/s^2). As `ipend linearize` (docs/CONTROL.md).\n"
          "Example: lin = model.linearize(np.zeros(3)); ipend.lqr(lin['A'], lin['B'], np.eye(6), np.eye(1))")
      .def(
          "equilibrium",
          [](const PyModel& p, py::handle name) {
            return equilibrium_out(equilibrium(p.model, string_arg("name", name)));
          },
          py::arg("name"),
          "equilibrium(name) -> dict: the rest equilibrium 'upright', 'downward' or one 'up'/'down' "
          "per link joined by '-' ('up-down'), in the model's frame: name, up (list of bool), "
          "q (n+1,), eigenvalues (complex, 2n+2), unstable_modes, marginal_modes, stable, "
          "tolerance.\nExample: model.equilibrium('upright')['unstable_modes']")
      .def(
          "equilibria",
          [](const PyModel& p, py::handle max_links) {
            const int most = static_cast<int>(std::min<long long>(
                integer_arg("max_links", max_links, 0), std::numeric_limits<int>::max()));
            py::list out;
            for (const Equilibrium<double>& e : equilibria(p.model, most))
              out.append(equilibrium_out(e));
            return out;
          },
          py::arg("max_links") = 12,
          "equilibria(max_links=12) -> list of dicts (as equilibrium(name)): all 2^n rest "
          "equilibria, for models of at most max_links links.\n"
          "Example: [e['name'] for e in model.equilibria() if e['stable']]")
      .def(
          "equations",
          [](const PyModel& p, py::handle format, py::handle symbolic, py::handle name,
             py::handle standalone) {
            EquationOptions o;
            o.format = parse_equation_format(string_arg("format", format));
            o.symbolic = bool_arg("symbolic", symbolic);
            o.name = string_arg("name", name);
            o.standalone = bool_arg("standalone", standalone);
            return equations(p.model, o);
          },
          py::arg("format") = "text", py::arg("symbolic") = false,
          py::arg("name") = "ipend_dynamics", py::arg("standalone") = false,
          "equations(format='text', symbolic=False, name='ipend_dynamics', standalone=False) -> "
          "str: the equations of motion as `ipend equations` writes them (docs/EQUATIONS.md): "
          "format 'text' or 'latex' (the Euler-Lagrange equations and M, h entry by entry), "
          "'octave', 'c' or 'python' (code computing (M, h, qdd) at (q, qdot, u)); symbolic: the "
          "parameters as symbols; name: the code's function name (octave, c); standalone: a "
          "complete LaTeX document (latex only).\n"
          "Example: print(ipend.models.load('single').equations(symbolic=True))")
      .def("plan_trajectory", &plan_trajectory_py, py::arg("t_final"), py::arg("dt"),
           py::arg("u_max"), py::arg("x_max") = py::none(), py::arg("start") = "downward",
           py::arg("target") = "upright", py::arg("hold") = 5.0, py::arg("margin") = 0.1,
           py::arg("max_iterations") = 2000,
           "plan_trajectory(t_final, dt, u_max, x_max=None, start='downward', "
           "target='upright', hold=5.0, margin=0.1, max_iterations=2000) -> dict: the swing-up "
           "(any rest-to-rest move between equilibria named as in equilibrium()) in t_final [s], "
           "a whole number of samples dt [s], under |u| <= u_max (N, or m/s^2) and |x| <= x_max "
           "[m] (None: no track limit), as `ipend swingup` (docs/SWINGUP.md): control-limited "
           "iLQR, TVLQR gains, then hold [s] of LQR at the target. The plan as ipend.read_plan "
           "gives it: t0, dt, u_max, maneuver_rows, z (rows, 2n+2), u (rows,), K (rows, 2n+2) "
           "(u = clip(u_k - K_k (z - z_k), +-u_max)); and the optimizer's report: cost, "
           "iterations, outer_iterations, converged, final_state_error, constraint_violation; "
           "starts (the multi-start's, each a dict name, converged, over_budget, iterations, "
           "cost, final_state_error) and winning_start (the plan's index in starts). "
           "Raises ipend.TrajectoryError when no motion is found. Releases the GIL.\n"
           "Example: ipend.models.load('quanser_ip02').plan_trajectory(3.0, 0.02, 8.6, x_max=0.35)");

  m.def(
      "lqr",
      [](py::handle A, py::handle B, py::handle Q, py::handle R) {
        return lqr_out(
            lqr(matrix_arg("A", A), matrix_arg("B", B), matrix_arg("Q", Q), matrix_arg("R", R)));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
      "lqr(A, B, Q, R) -> dict K, X, closed_loop_eigenvalues, residual: the continuous LQR gain "
      "u = -K z minimizing the integral of z'Qz + u'Ru for z' = A z + B u. A (m, m), B (m, p), "
      "Q (m, m) symmetric >= 0, R (p, p) > 0; K (p, m), X (m, m) the Riccati solution "
      "(docs/CONTROL.md).\nExample: lin = model.linearize(np.zeros(3)); "
      "K = ipend.lqr(lin['A'], lin['B'], np.eye(6), np.eye(1))['K']");
  m.def(
      "dlqr",
      [](py::handle A, py::handle B, py::handle Q, py::handle R) {
        return lqr_out(
            dlqr(matrix_arg("A", A), matrix_arg("B", B), matrix_arg("Q", Q), matrix_arg("R", R)));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
      "dlqr(A, B, Q, R) -> dict K, X, closed_loop_eigenvalues, residual: the discrete LQR gain "
      "u_k = -K z_k for z_{k+1} = A z_k + B u_k (shapes as lqr; A, B from c2d).\n"
      "Example: Ad, Bd = ipend.c2d(lin['A'], lin['B'], 0.01); ipend.dlqr(Ad, Bd, np.eye(6), np.eye(1))");
  m.def(
      "c2d",
      [](py::handle A, py::handle B, py::handle dt) {
        const DiscreteSystem<double> d =
            c2d(matrix_arg("A", A), matrix_arg("B", B), scalar_arg("dt", dt));
        // (c2d itself refuses an e^(A dt) that overflows, naming dt.)
        return py::make_tuple(matrix_out(d.A), matrix_out(d.B));
      },
      py::arg("A"), py::arg("B"), py::arg("dt"),
      "c2d(A, B, dt) -> (Ad, Bd): the zero-order-hold discretization, Ad = e^(A dt) (m, m), "
      "Bd (m, p), for the sample time dt [s].\nExample: Ad, Bd = ipend.c2d(lin['A'], lin['B'], 0.01)");
  m.def(
      "controllability",
      [](py::handle A, py::handle B, py::handle tol) {
        return rank_test_out(
            controllability(matrix_arg("A", A), matrix_arg("B", B), scalar_arg("tol", tol)));
      },
      py::arg("A"), py::arg("B"), py::arg("tol") = 1e-9,
      "controllability(A, B, tol=1e-9) -> dict full, rank, size, singular_values, mode_margins, "
      "eigenvalues, tolerance: the controllable subspace of z' = A z + B u (orthogonal staircase; "
      "rank > tol max(|A|, |B|)), full = controllable, singular_values of the column-scaled "
      "Krylov matrix [B, AB, ...] (descending), mode_margins min sv [A - lambda I, B] per "
      "eigenvalue of A (0: that mode is uncontrollable), as `ipend linearize` reports them. "
      "A (m, m), B (m, p).\nExample: ipend.controllability(lin['A'], lin['B'])['full']");
  m.def(
      "observability",
      [](py::handle A, py::handle C, py::handle tol) {
        return rank_test_out(
            observability(matrix_arg("A", A), matrix_arg("C", C), scalar_arg("tol", tol)));
      },
      py::arg("A"), py::arg("C"), py::arg("tol") = 1e-9,
      "observability(A, C, tol=1e-9) -> dict as controllability: the observable subspace of "
      "(A, C), y = C z (the controllability of (A', C')). A (m, m), C (r, m).\n"
      "Example: ipend.observability(lin['A'], np.eye(6)[:2])['full']  # x and theta_1 measured");
  m.def("_simulate", &simulate_py, py::arg("model"), py::arg("t_end"), py::arg("q0") = py::none(),
        py::arg("v0") = py::none(), "The kernel of ipend.simulate (its docstring).");
  bind_batch(m, model);
  bind_sweep(m);
  bind_identify(model);
}
