// SPDX-License-Identifier: MIT
// `ipend identify MODEL RUN.csv [RUN.csv …] --fit FIELDS -o FITTED.json [--validate RUN.csv …]
// [--report REPORT.json] [--plot FIT.png]`: model-file fields fitted to recorded runs (docs/IDENTIFY.md), through
// ipend/estimation/identify.hpp.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <ipend/estimation/identify.hpp>
#include <ipend/io/identify_report.hpp>
#include <ipend/io/json.hpp>
#include <ipend/io/plot.hpp>
#include <ipend/io/run_csv.hpp>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "gnuplot.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_identify {
namespace {

using ipend::cli::UsageError;
using Json = nlohmann::ordered_json;

struct Options {
  std::string model, output, report, plot;
  std::vector<std::string> runs, validate, fit;
  double rate_window = 0.02, segment = 0.5;
  std::string input_hold = "linear";
  bool quiet = false, equation_error_only = false;
};

std::vector<ipend::MeasuredRun> read_runs(const std::vector<std::string>& paths,
                                          const ipend::Description& d, const std::string& option) {
  std::vector<ipend::MeasuredRun> runs;
  const ipend::RunInput input =
      d.input == ipend::Input::force ? ipend::RunInput::force : ipend::RunInput::acceleration;
  for (const std::string& path : paths) {
    ipend::cli::TextStream in(ipend::cli::read_text(path, ipend::cli::FileKind::csv));
    try {
      runs.push_back(ipend::read_measured_run(in, ipend::cli::input_name(path),
                                              static_cast<int>(d.links.size()), input));
    } catch (const ipend::InvalidArgument& e) {
      throw UsageError(option + e.what());
    }
  }
  return runs;
}

void run(const Options& o) {
  const auto start_time = std::chrono::steady_clock::now();
  if (!(o.rate_window > 0.0))
    throw UsageError("--rate-window: must be > 0 s, got " + ipend::format_number(o.rate_window));
  if (!(o.segment > 0.0))
    throw UsageError("--segment: must be > 0 s, got " + ipend::format_number(o.segment));
  std::vector<std::string> inputs{o.model};
  for (const auto& r : o.runs) inputs.push_back(r);
  for (const auto& r : o.validate) inputs.push_back(r);
  ipend::cli::check_output("-o", o.output, inputs);
  if (!o.report.empty()) ipend::cli::check_output("--report", o.report, inputs);
  if (!o.plot.empty()) {
    ipend::cli::check_output("--plot", o.plot, inputs);
    ipend::cli::gnuplot::check_image_name("--plot", o.plot, "identify --plot", "PNG");
  }
  for (const std::string* other : {&o.report, &o.plot})
    if (!other->empty() && ipend::cli::same_file(*other, o.output))
      throw UsageError((other == &o.report ? "--report: " : "--plot: ") + *other + " is also the -o file");
  if (!o.plot.empty() && !o.report.empty() && ipend::cli::same_file(o.plot, o.report))
    throw UsageError("--plot: " + o.plot + " is also the --report file");
  const ipend::Description start = ipend::cli::read_model(o.model);
  const int links = static_cast<int>(start.links.size());
  const std::vector<ipend::MeasuredRun> runs = read_runs(o.runs, start, "");
  const std::vector<ipend::MeasuredRun> checks = read_runs(o.validate, start, "--validate: ");
  std::vector<std::string> fields;
  for (const std::string& entry : o.fit) {
    std::size_t from = 0;
    while (from <= entry.size()) {
      const std::size_t comma = std::min(entry.find(',', from), entry.size());
      fields.push_back(entry.substr(from, comma - from));
      from = comma + 1;
    }
  }
  ipend::IdentifyOptions options;
  options.rate_half_width = o.rate_window;
  options.segment = o.segment;
  options.output_error = !o.equation_error_only;
  if (o.input_hold != "linear" && o.input_hold != "held")
    throw UsageError("--input: expected linear or held, got '" + ipend::shown(o.input_hold) + "'");
  options.input_held = o.input_hold == "held";
  ipend::IdentifyResult result;
  std::vector<ipend::RunResidual> validation;
  try {
    result = ipend::identify(start, runs, fields, options);
    if (!checks.empty()) validation = ipend::run_residuals(result.model, checks, options);
  } catch (const ipend::InvalidArgument& e) {
    const std::string what = e.what();
    throw UsageError(what.rfind("fit:", 0) == 0 ? "--" + what : what);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();

  ipend::cli::write_file_atomically("-o", o.output, inputs, [&](std::ostream& out) {
    out << ipend::to_json(result.model).dump(2) << "\n";
  });
  if (!o.report.empty()) {
    const Json report = ipend::identify_report(start, result, validation, options, seconds);
    ipend::cli::write_file_atomically("--report", o.report, inputs,
                                      [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  }
  if (!o.plot.empty()) {
    // The first fitted run: measured against the fitted model's segments.
    ipend::PlotOptions plot;
    plot.title = runs[0].name + ": measured and simulated (fitted model, segments of " +
                 ipend::format_number(o.segment) + " s from the measured state)";
    const Eigen::MatrixXd simulated = ipend::segment_predictions(result.model, runs[0], options);
    plot.height = 250 * (links + 1);
    if (plot.height > 4096) plot.height = 4096;
    ipend::cli::gnuplot::render(ipend::gnuplot_fit_plot(runs[0].t, runs[0].q, simulated, plot, ""),
                                o.plot, "ipend_identify_", "\x89PNG\r\n\x1a\n",
                                "gnuplot wrote no PNG (does it have the pngcairo or png terminal?)",
                                "--plot");
  }
  if (!o.quiet) {
    std::printf("%-26s %12s %12s %12s\n", "field", "start", "fitted", "std. error");
    for (const ipend::FieldEstimate& f : result.fields) {
      char se[32] = "held";
      if (f.identifiable) std::snprintf(se, sizeof se, "%.3g", f.standard_error);
      std::printf("%-26s %12.6g %12.6g %12s\n", f.path.c_str(), f.start, f.value, se);
    }
    for (const std::string& d : result.unidentifiable)
      std::printf("not identifiable (held at the start): %s\n", d.c_str());
    std::printf("%d + %d iterations (equation error, output error), %.3g s; wrote %s\n",
                result.iterations, result.output_iterations, seconds, o.output.c_str());
  }
}

const ipend::cli::Registration reg{
    {"identify", "Fit model-file fields to recorded runs (CSV): fitted model, error bars",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Each RUN.csv has the columns t, x, theta1..thetaN (by name; x_dot, thetaK_dot "
           "optional, else estimated) and the input: force (or u) for force-input models, u (the "
           "cart acceleration, optional) for acceleration-input ones. --fit lists model-file "
           "fields, * for every link: cart.mass, cart.damping, cart.coulomb, links.*.mass, "
           "links.*.com, links.*.inertia, links.*.damping, links.*.coulomb, "
           "links.*.weight.mass, links.*.weight.position, gravity (links count from 1). The "
           "method, the report and what can be identified: docs/IDENTIFY.md.\n"
           "Example: ipend identify rig.json run1.csv run2.csv --fit "
           "cart.damping,cart.coulomb,links.*.inertia,links.*.damping -o fitted.json --report "
           "report.json\n");
       app.add_option("model", o->model, "start model file (JSON)")->required();
       app.add_option("runs", o->runs, "recorded run CSVs to fit")->required();
       app.add_option("--fit", o->fit, "fields to fit, comma-separated")->required();
       app.add_option("-o,--output", o->output, "fitted model file to write (JSON)")->required();
       app.add_option("--validate", o->validate, "run CSVs to report the fitted model's error on");
       app.add_option("--report", o->report, "report to write (JSON)");
       app.add_option("--plot", o->plot,
                      "PNG of the first run: measured and simulated x and angles (gnuplot)");
       ipend::cli::real(app.add_option(
           "--rate-window", o->rate_window,
           "half-width [s] of the rate estimate's local cubic fit (default 0.02)"));
       ipend::cli::real(app.add_option(
           "--segment", o->segment, "length [s] of the output-error segments (default 0.5)"));
       app.add_option("--input", o->input_hold,
                      "the recorded input between samples in the simulated segments: linear "
                      "(default; a sampled continuous force) or held (a digital controller's "
                      "zero-order hold)");
       app.add_flag("--equation-error-only", o->equation_error_only,
                    "skip the output-error refinement (docs/IDENTIFY.md)");
       app.add_flag("-q,--quiet", o->quiet, "print nothing but errors");
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_identify
