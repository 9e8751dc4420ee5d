// SPDX-License-Identifier: MIT
// The sweeps' kernel (ipend.sweep, docs/SWEEPS.md): many closed loops of one model under one
// plan (control/closed_loops.hpp) in C++ without the GIL, and the plan file's reader
// (io/plan_csv.hpp) for ipend.read_plan. One- and two-link models run as Model<double, 1> and
// Model<double, 2>, their steps in SIMD lanes.
#include <cmath>
#include <ipend/control/closed_loops.hpp>
#include <ipend/io/plan_csv.hpp>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common.hpp"

namespace ipend::python {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

py::dict closed_loops_py(const PyModel& p, py::handle z0, py::handle t0, py::handle dt,
                         py::handle u_max, py::handle plan_z, py::handle plan_u,
                         py::handle plan_k, py::handle target, py::handle t_end,
                         py::handle step, py::handle tol, py::handle rail) {
  const int nz = 2 * p.model.nv();
  const ArrayArg za("z0", z0, {-1, nz});
  const py::ssize_t rows = za.rows();
  const ArrayArg pz("plan.z", plan_z, {-1, nz});
  const ArrayArg pu("plan.u", plan_u, {pz.rows()}), pk("plan.K", plan_k, {pz.rows(), nz});
  const ArrayArg ta("target", target, {nz});
  Plan plan;
  plan.t0 = scalar_arg("plan.t0", t0);
  plan.dt = scalar_arg("plan.dt", dt);
  plan.u_max = scalar_arg("plan.u_max", u_max);
  plan.links = p.model.links();
  plan.maneuver_rows = static_cast<int>(pz.rows());
  plan.z = Eigen::Map<const RowMajor>(pz.data(), pz.rows(), nz).transpose();
  plan.u = Eigen::Map<const Eigen::VectorXd>(pu.data(), pz.rows());
  plan.K = Eigen::Map<const RowMajor>(pk.data(), pz.rows(), nz);
  LoopCriteria c;
  c.t_end = scalar_arg("t_end", t_end);
  c.step = scalar_arg("step", step);
  c.tol = scalar_arg("tol", tol);
  c.rail = scalar_arg("rail", rail);
  c.target = Eigen::Map<const Eigen::VectorXd>(ta.data(), nz);
  // ClosedLoops::run checks the plan and the criteria (check_plan, check_loop_criteria).
  std::vector<LoopOutcome> out(static_cast<std::size_t>(rows));
  {
    py::gil_scoped_release release;
    const auto run = [&](const auto& mod) {
      ClosedLoops<std::decay_t<decltype(mod)>::Links> loops(mod, rows);
      loops.run(plan, c, za.data(), rows, out.data());
    };
    if (p.fixed1)
      run(*p.fixed1);
    else if (p.fixed2)
      run(*p.fixed2);
    else
      run(p.model);
  }
  py::array_t<bool> success(rows);
  py::array_t<double> peak_u(rows), peak_x(rows), final_error(rows);
  for (py::ssize_t r = 0; r < rows; ++r) {
    const LoopOutcome& o = out[static_cast<std::size_t>(r)];
    success.mutable_data()[r] = o.success;
    peak_u.mutable_data()[r] = o.peak_u;
    peak_x.mutable_data()[r] = o.peak_x;
    final_error.mutable_data()[r] = o.final_error;
  }
  py::dict d;
  d["success"] = success;
  d["peak_u"] = peak_u;
  d["peak_x"] = peak_x;
  d["final_error"] = final_error;
  return d;
}

}  // namespace

void bind_sweep(py::module_& m) {
  m.def("_closed_loops", &closed_loops_py, py::arg("model"), py::arg("z0"), py::arg("t0"),
        py::arg("dt"), py::arg("u_max"), py::arg("plan_z"), py::arg("plan_u"), py::arg("plan_k"),
        py::arg("target"), py::arg("t_end"), py::arg("step"), py::arg("tol"), py::arg("rail"),
        "Closed loops of every row of z0 under the plan rows (z*, u*, K) held dt apart from t0, "
        "RK4 steps <= step, to t_end: dict of success, peak_u, peak_x, final_error per row "
        "(control/closed_loops.hpp; without the GIL).");
  m.def(
      "_read_plan",
      [](py::handle text, py::handle links, py::handle u_max, py::handle source) {
        const std::string t = string_arg("text", text);
        const int n = static_cast<int>(integer_arg("links", links, 1));
        const double um = scalar_arg("u_max", u_max);
        const std::string s = string_arg("source", source);
        std::istringstream in(t);
        Plan plan;
        {
          py::gil_scoped_release release;
          plan = read_plan(in, n, um, s);
        }
        return plan_arrays(plan);
      },
      py::arg("text"), py::arg("links"), py::arg("u_max"), py::arg("source"),
      "The plan file's text (io/plan_csv.hpp) as a dict t0, dt, u_max, maneuver_rows, z, u, K.");
}

}  // namespace ipend::python
