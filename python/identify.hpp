// SPDX-License-Identifier: MIT
#pragma once
// Model.identify (docs/PYTHON.md, docs/IDENTIFY.md): runs as CSV paths or dicts of numpy columns
// (ipend.simulate's result is one; python/ipend/__init__.py turns 2-D arrays into such dicts),
// the library's identify and report, the fitted model and the report (JSON text, which the
// Python side turns into a dict). Included by module.cpp.
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ipend/io/identify_report.hpp>
#include <ipend/io/run_csv.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "common.hpp"

namespace ipend::python {
namespace identify_detail {

/// A dict of columns as a MeasuredRun: t, x, theta1 … thetaN required, x_dot … all or none,
/// force (or u) for the force input, u optional for the acceleration input; angles unwrapped.
MeasuredRun run_from_dict(const py::dict& d, int links, bool force, const std::string& name) {
  const auto column = [&](const std::string& key, std::vector<double>& out) {
    if (!d.contains(key.c_str())) return false;
    const std::string arg = name + "[\"" + key + "\"]";
    const ArrayArg a(arg.c_str(), d[key.c_str()], {-1});
    out.assign(a.data(), a.data() + a.rows());
    return true;
  };
  MeasuredRun run;
  run.name = name;
  if (!column("t", run.t)) fail(name, "has no column t");
  const auto samples = static_cast<Eigen::Index>(run.t.size());
  const auto require_length = [&](const std::string& key, const std::vector<double>& v) {
    if (static_cast<Eigen::Index>(v.size()) != samples)
      fail(name + "[\"" + key + "\"]", "expected " + std::to_string(samples) +
                                           " samples (as t), got " + std::to_string(v.size()));
  };
  std::vector<std::string> names{"x"}, rate_names{"x_dot"};
  for (int i = 1; i <= links; ++i) {
    names.push_back("theta" + std::to_string(i));
    rate_names.push_back("theta" + std::to_string(i) + "_dot");
  }
  run.q.resize(samples, links + 1);
  std::vector<double> v;
  for (int c = 0; c <= links; ++c) {
    if (!column(names[static_cast<std::size_t>(c)], v)) fail(name, "has no column " + names[static_cast<std::size_t>(c)]);
    require_length(names[static_cast<std::size_t>(c)], v);
    run.q.col(c) = Eigen::Map<const Eigen::VectorXd>(v.data(), samples);
  }
  unwrap_angles(run.q);
  int rates = 0;
  for (const std::string& r : rate_names) rates += d.contains(r.c_str()) ? 1 : 0;
  if (rates == links + 1) {
    run.v.resize(samples, links + 1);
    for (int c = 0; c <= links; ++c) {
      column(rate_names[static_cast<std::size_t>(c)], v);
      require_length(rate_names[static_cast<std::size_t>(c)], v);
      run.v.col(c) = Eigen::Map<const Eigen::VectorXd>(v.data(), samples);
    }
  } else if (rates > 0) {
    fail(name, "has " + std::to_string(rates) + " of the " + std::to_string(links + 1) +
                   " rate columns (give x_dot, theta1_dot, ... all or none)");
  }
  const std::string input = force && d.contains("force") ? "force" : "u";
  if (column(input, v)) {
    require_length(input, v);
    run.u = Eigen::Map<const Eigen::VectorXd>(v.data(), samples);
  } else if (force) {
    fail(name, "has no input column force (or u); the model's input is the cart force");
  }
  return run;
}

std::vector<MeasuredRun> runs_arg(const char* what, py::handle list, const Description& d) {
  if (!py::isinstance<py::list>(list) && !py::isinstance<py::tuple>(list))
    fail(what, "expected a list of runs (CSV paths, dicts of columns or 2-D arrays), got " +
                   type_name(list));
  const int links = static_cast<int>(d.links.size());
  const bool force = d.input == Input::force;
  std::vector<MeasuredRun> runs;
  int k = 0;
  for (py::handle item : list) {
    const std::string name = std::string(what) + "[" + std::to_string(k++) + "]";
    if (py::isinstance<py::str>(item)) {
      const std::string path = item.cast<std::string>();
      errno = 0;
      std::ifstream in(path, std::ios::binary);
      // The OS's reason, as the CLI gives it: "runs[0]: cannot open 'x.csv': No such file or directory".
      if (!in)
        fail(name, "cannot open '" + detail::shown(path) + "': " +
                       (errno ? std::strerror(errno) : "unreadable"));
      std::error_code ec;
      if (std::filesystem::is_directory(path, ec))
        fail(name, "cannot open '" + detail::shown(path) + "': Is a directory");
      runs.push_back(read_measured_run(in, path, links, force ? RunInput::force : RunInput::acceleration));
    } else if (py::isinstance<py::dict>(item)) {
      runs.push_back(run_from_dict(item.cast<py::dict>(), links, force, name));
    } else {
      fail(name,
           "expected a CSV path (str), a dict of columns or a 2-D array, got " + type_name(item));
    }
  }
  return runs;
}

py::tuple identify_py(const PyModel& model, py::handle runs_obj, py::handle fit_obj,
                      py::handle validate_obj, py::handle rate_window, py::handle segment,
                      py::handle output_error, py::handle input_held) {
  const Description& start = model.model.description();
  std::vector<std::string> fields;
  if (py::isinstance<py::str>(fit_obj)) fail("fit", "expected a list of field names, got a str");
  if (!py::isinstance<py::list>(fit_obj) && !py::isinstance<py::tuple>(fit_obj))
    fail("fit", "expected a list of field names, got " + type_name(fit_obj));
  for (py::handle f : fit_obj) fields.push_back(string_arg("fit", f));
  IdentifyOptions o;
  o.rate_half_width = scalar_arg("rate_window", rate_window);
  o.segment = scalar_arg("segment", segment);
  o.output_error = bool_arg("output_error", output_error);
  o.input_held = bool_arg("input_held", input_held);
  if (!(o.rate_half_width > 0.0)) fail("rate_window", "must be > 0 s, got " + format_number(o.rate_half_width));
  const std::vector<MeasuredRun> runs = runs_arg("runs", runs_obj, start);
  const std::vector<MeasuredRun> checks =
      validate_obj.is_none() ? std::vector<MeasuredRun>() : runs_arg("validate", validate_obj, start);
  const auto t0 = std::chrono::steady_clock::now();
  const IdentifyResult result = identify(start, runs, fields, o);
  const std::vector<RunResidual> validation =
      checks.empty() ? std::vector<RunResidual>() : run_residuals(result.model, checks, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return py::make_tuple(PyModel(result.model),
                        identify_report(start, result, validation, o, seconds).dump());
}

}  // namespace identify_detail

inline void bind_identify(py::class_<PyModel>& model) {
  model.def("_identify", &identify_detail::identify_py, py::arg("runs"), py::arg("fit"), py::arg("validate") = py::none(),
            py::arg("rate_window") = 0.02, py::arg("segment") = 0.5, py::arg("output_error") = true,
            py::arg("input_held") = false,
            "The kernel of Model.identify (its docstring): runs as CSV paths, dicts of columns or "
            "2-D arrays; returns (fitted Model, the --report JSON text).");
}

}  // namespace ipend::python
