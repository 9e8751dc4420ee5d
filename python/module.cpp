// SPDX-License-Identifier: MIT
// The extension ipend._ipend: the model, its one-state functions, model files, simulation and
// control design (docs/PYTHON.md). The batched kernels and environment cores are in batch.cpp.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <ipend/control/lqr.hpp>
#include <ipend/control/equilibria.hpp>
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
  m.def(
      "_empty", []() {}, "An empty function: the floor of the per-call overhead (bench/).");
  m.def(
      "_empty3", [](py::handle, py::handle, py::handle) {},
      "An empty function of three arguments (bench/).");

  py::class_<PyModel> model(m, "Model");
  model
      .def_static(
          "_from_file", [](const std::string& path) { return PyModel(load_model(path)); },
          py::arg("path"))
      .def_static("_from_json", &from_json_text, py::arg("text"))
      .def("_to_json", [](const PyModel& p) { return to_json(p.model.description()).dump(); })
      .def_property_readonly("links", [](const PyModel& p) { return p.model.links(); })
      .def_property_readonly("nv", [](const PyModel& p) { return p.model.nv(); })
      .def_property_readonly("gravity", [](const PyModel& p) { return p.model.gravity(); })
      .def_property_readonly("total_mass", [](const PyModel& p) { return p.model.total_mass(); })
      .def_property_readonly("frame",
                             [](const PyModel& p) {
                               const Frame& f = p.model.description().frame;
                               return std::make_pair(std::string(to_string(f.reference)),
                                                     std::string(to_string(f.direction)));
                             })
      .def_property_readonly(
          "angles", [](const PyModel& p) { return to_string(p.model.description().angles); })
      .def_property_readonly(
          "friction", [](const PyModel& p) { return to_string(p.model.description().friction); })
      .def_property_readonly("simplified", [](const PyModel& p) { return p.model.simplified(); })
      .def_property_readonly("input", [](const PyModel& p) { return to_string(p.model.input()); })
      .def_property_readonly(
          "lengths",
          [](const PyModel& p) { return vector_out(p.model.length().data() + 1, p.model.links()); })
      .def(
          "mass_matrix",
          [](PyModel& p, py::handle q) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            return matrix_out(mass_matrix(p.model, p.data, VecMap(qa.data(), nv)));
          },
          py::arg("q"))
      .def(
          "bias_forces",
          [](PyModel& p, py::handle q, py::handle v) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const Eigen::VectorXd& h =
                bias_forces(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv));
            require_finite_result("h", h);
            return vector_out(h.data(), nv);
          },
          py::arg("q"), py::arg("v"))
      .def(
          "gravity_forces",
          [](PyModel& p, py::handle q) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv});
            const Eigen::VectorXd& g = gravity_forces(p.model, p.data, VecMap(qa.data(), nv));
            return vector_out(g.data(), nv);
          },
          py::arg("q"))
      .def(
          "forward_dynamics",
          [](PyModel& p, py::handle q, py::handle v, py::handle u) {
            const int nv = p.model.nv();
            const double uu = scalar_arg("u", u);
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const Eigen::VectorXd& qdd =
                forward_dynamics(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv), uu);
            warn_if_ill_conditioned(p.model, qa.data());
            require_finite_result("qdd", qdd);
            return vector_out(qdd.data(), nv);
          },
          py::arg("q"), py::arg("v"), py::arg("u") = 0.0)
      .def(
          "inverse_dynamics",
          [](PyModel& p, py::handle q, py::handle v, py::handle qdd) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv}), aa("qdd", qdd, {nv});
            const Eigen::VectorXd& Q = rnea(p.model, p.data, VecMap(qa.data(), nv),
                                            VecMap(va.data(), nv), VecMap(aa.data(), nv));
            require_finite_result("Q", Q, kStateOrQdd);
            return vector_out(Q.data(), nv);
          },
          py::arg("q"), py::arg("v"), py::arg("qdd"))
      .def(
          "energies",
          [](PyModel& p, py::handle q, py::handle v) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            const double T =
                kinetic_energy(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv));
            const double V = potential_energy(p.model, p.data, VecMap(qa.data(), nv));
            if (!(std::isfinite(T) && std::isfinite(V))) result_error("energy", kStateOrForce);
            return std::make_pair(T, V);
          },
          py::arg("q"), py::arg("v"))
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
          py::arg("q"))
      .def(
          "forward_dynamics_derivatives",
          [](PyModel& p, py::handle q, py::handle v, py::handle u) {
            const int nv = p.model.nv();
            const double uu = scalar_arg("u", u);
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv});
            forward_dynamics_derivatives(p.model, p.data, VecMap(qa.data(), nv),
                                         VecMap(va.data(), nv), uu);
            warn_if_ill_conditioned(p.model, qa.data());
            require_finite_result("qdd", p.data.qdd);
            require_finite_result("dqdd_dq", p.data.dqdd_dq);
            require_finite_result("dqdd_dv", p.data.dqdd_dv);
            require_finite_result("dqdd_du", p.data.dqdd_du);
            return py::make_tuple(vector_out(p.data.qdd.data(), nv), matrix_out(p.data.dqdd_dq),
                                  matrix_out(p.data.dqdd_dv),
                                  vector_out(p.data.dqdd_du.data(), nv));
          },
          py::arg("q"), py::arg("v"), py::arg("u") = 0.0)
      .def(
          "inverse_dynamics_derivatives",
          [](PyModel& p, py::handle q, py::handle v, py::handle qdd) {
            const int nv = p.model.nv();
            const ArrayArg qa("q", q, {nv}), va("v", v, {nv}), aa("qdd", qdd, {nv});
            rnea_derivatives(p.model, p.data, VecMap(qa.data(), nv), VecMap(va.data(), nv),
                             VecMap(aa.data(), nv));
            require_finite_result("dtau_dq", p.data.dtau_dq, kStateOrQdd);
            require_finite_result("dtau_dv", p.data.dtau_dv, kStateOrQdd);
            return py::make_tuple(matrix_out(p.data.dtau_dq), matrix_out(p.data.dtau_dv),
                                  matrix_out(p.data.M));
          },
          py::arg("q"), py::arg("v"), py::arg("qdd"))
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
              require_finite_result("z+", p.step.next, kStateForceOrDt);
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
            require_finite_result("z+", p.step.next, kStateForceOrDt);
            require_finite_result("A", p.step.A, kStateForceOrDt);
            require_finite_result("B", p.step.B, kStateForceOrDt);
            return py::object(py::make_tuple(vector_out(p.step.next.data(), nz),
                                             matrix_out(p.step.A),
                                             vector_out(p.step.B.data(), nz)));
          },
          py::arg("z"), py::arg("u"), py::arg("dt"), py::arg("method") = "rk4",
          py::arg("jacobians") = false)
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
            require_finite_result("A", lin.A, kOperatingPoint);
            require_finite_result("B", lin.B, kOperatingPoint);
            require_finite_result("f", lin.f, kOperatingPoint);
            py::dict d;
            d["A"] = matrix_out(lin.A);
            d["B"] = matrix_out(lin.B);
            d["f"] = vector_out(lin.f.data(), lin.f.size());
            return d;
          },
          py::arg("q"), py::arg("v") = py::none(), py::arg("u") = 0.0)
      .def(
          "equilibrium",
          [](const PyModel& p, py::handle name) {
            return equilibrium_out(equilibrium(p.model, string_arg("name", name)));
          },
          py::arg("name"))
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
          py::arg("max_links") = 12);

  m.def(
      "lqr",
      [](py::handle A, py::handle B, py::handle Q, py::handle R) {
        return lqr_out(
            lqr(matrix_arg("A", A), matrix_arg("B", B), matrix_arg("Q", Q), matrix_arg("R", R)));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"));
  m.def(
      "dlqr",
      [](py::handle A, py::handle B, py::handle Q, py::handle R) {
        return lqr_out(
            dlqr(matrix_arg("A", A), matrix_arg("B", B), matrix_arg("Q", Q), matrix_arg("R", R)));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"));
  m.def(
      "c2d",
      [](py::handle A, py::handle B, py::handle dt) {
        const DiscreteSystem<double> d =
            c2d(matrix_arg("A", A), matrix_arg("B", B), scalar_arg("dt", dt));
        // (c2d itself refuses an e^(A dt) that overflows, naming dt.)
        return py::make_tuple(matrix_out(d.A), matrix_out(d.B));
      },
      py::arg("A"), py::arg("B"), py::arg("dt"));
  m.def("_simulate", &simulate_py, py::arg("model"), py::arg("t_end"), py::arg("q0") = py::none(),
        py::arg("v0") = py::none());
  bind_batch(m, model);
  bind_sweep(m);
  bind_identify(model);
}
