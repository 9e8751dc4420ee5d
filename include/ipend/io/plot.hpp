// SPDX-License-Identifier: MIT
#pragma once

/// Plots of a recorded run (`ipend plot`, docs/SIMULATION.md): the columns t, x, theta1 …
/// thetaN read from any CSV with that header (ipend simulate's, a swing-up plan), and a gnuplot
/// script that draws them as a PNG in two panels, x(t) and every θ_i(t). No physics: only the
/// CSV's columns and gnuplot's commands.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <istream>
#include <string>
#include <system_error>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/io/csv.hpp"
#include "ipend/io/gnuplot_script.hpp"
#include "ipend/io/run_csv.hpp"

namespace ipend {

/// The plotted columns of a run: times t_k [s], cart positions x_k [m], per link i the angles
/// θ_i(t_k) [rad] (angles[i - 1]), one entry per sample; and the input (column `input_name`,
/// force or u) when the CSV has one, else both empty.
struct RunSeries {
  std::vector<double> t, x;
  std::vector<std::vector<double>> angles;
  std::vector<double> input;
  std::string input_name;
};

/// How the plot looks: the PNG size in pixels (each 64 … 4096), the title over both panels and
/// the label of the angle panel.
struct PlotOptions {
  int width = 1000;
  int height = 600;
  std::string title;
  std::string angle_label = "angle [rad]";
};

/// Throws InvalidArgument "width: must be in [64, 4096] pixels, got 20" (or height) unless both
/// sizes are in [64, 4096]; gnuplot_run_plot checks the same.
inline void check_plot_options(const PlotOptions& o) {
  if (o.width < 64 || o.width > 4096)
    detail::fail("width", "must be in [64, 4096] pixels, got " + std::to_string(o.width));
  if (o.height < 64 || o.height > 4096)
    detail::fail("height", "must be in [64, 4096] pixels, got " + std::to_string(o.height));
}

/// Reads the columns t, x, theta1 … thetaN of a run CSV: a header row naming the columns (in any
/// order, each name once; thetaN is the last of theta1, theta2, … present, and `links` ≥ 0 demands
/// exactly that many), then one row per sample with as many fields as the header. Only the read
/// columns must be numbers, finite, and t strictly increasing; blank lines and a UTF-8 byte order
/// mark are skipped. The input column, `force` or else `u`, is read too when there is one. Throws
/// InvalidArgument starting with `source` (and the line): a missing column ("run.csv: no column
/// t in the header …"), a field that is not a number ("run.csv:4: theta1: 'a' is not a number"),
/// fewer than two samples (no line to draw). The CSV dialect is csv.hpp's; the reader is io/run_csv.hpp's, angles as written.
inline RunSeries read_run_series(std::istream& in, const std::string& source, int links = -1) {
  const MeasuredRun run = read_measured_run(in, source, links, RunInput::any, false);
  if (run.t.size() < 2)
    detail::fail(source, "has one sample (t = " + format_number(run.t[0]) + "): a plot needs two or more");
  RunSeries r;
  r.t = run.t;
  if (run.u.size() > 0) {
    r.input.assign(run.u.data(), run.u.data() + run.u.size());
    r.input_name = run.input_column;
  }
  const auto samples = static_cast<std::size_t>(run.q.rows());
  r.x.resize(samples);
  r.angles.assign(static_cast<std::size_t>(run.q.cols() - 1), std::vector<double>(samples));
  for (std::size_t k = 0; k < samples; ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    r.x[k] = run.q(row, 0);
    for (std::size_t i = 0; i < r.angles.size(); ++i) r.angles[i][k] = run.q(row, static_cast<Eigen::Index>(i + 1));
  }
  return r;
}

namespace detail {

/// The PNG terminal lines of ipend's plots: pngcairo when this gnuplot has it, else png; then
/// the output (gnuplot_set_output).
inline std::string gnuplot_png_terminal(const PlotOptions& o, const std::string& png_path) {
  const std::string size = std::to_string(o.width) + "," + std::to_string(o.height);
  return "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
         "  set terminal pngcairo size " +
         size +
         " font 'sans,10' noenhanced\n"
         "} else {\n"
         "  set terminal png size " +
         size +
         " noenhanced\n"
         "}\n" +
         gnuplot_set_output(png_path, "png_path");
}

}  // namespace detail

/// A gnuplot script that writes the run to `png_path` (empty: gnuplot's standard output, as `ipend
/// plot` uses it; a name with a control byte is refused) as a PNG of o.width × o.height pixels:
/// the pngcairo terminal when this gnuplot has it (GPVAL_TERMINALS), else the libgd png one;
/// panels over t [s]: x [m], θ_1 … θ_N (one curve each, keyed theta1 …) and, when the run has
/// an input column, the input (force [N] or u) below them; the data inline (a datablock), so the
/// script is the only file gnuplot reads.
inline std::string gnuplot_run_plot(const RunSeries& r, const PlotOptions& o,
                                    const std::string& png_path) {
  check_plot_options(o);
  if (r.t.empty() || r.x.size() != r.t.size() || r.angles.empty())
    detail::fail("run", "expected samples of t, x and at least one angle");
  for (const std::vector<double>& a : r.angles)
    if (a.size() != r.t.size()) detail::fail("run", "expected one angle per time in every column");
  const bool input = !r.input.empty();
  if (input && r.input.size() != r.t.size()) detail::fail("run", "expected one input per time");
  using detail::gnuplot_quoted;
  std::string g;
  g += "# ipend plot: " + std::to_string(r.t.size()) + " samples, " +
       std::to_string(r.angles.size()) + " angles\n";
  g += detail::gnuplot_png_terminal(o, png_path);
  g += "$run << EOD\n";
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    g += format_number(r.t[k]) + " " + format_number(r.x[k]);
    for (const std::vector<double>& a : r.angles) g += " " + format_number(a[k]);
    if (input) g += " " + format_number(r.input[k]);
    g += "\n";
  }
  g += "EOD\n";
  g += "set grid\nset key outside right top\nset lmargin 12\nset rmargin 16\n";
  g += std::string("set multiplot layout ") + (input ? "3" : "2") + ",1 title " + gnuplot_quoted(o.title) + "\n";
  g += "set ylabel 'x [m]'\nunset xlabel\n";
  g += "plot $run using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'x'\n";
  g += "set ylabel " + gnuplot_quoted(o.angle_label) + "\n" + (input ? "" : "set xlabel 't [s]'\n");
  g += "plot for [i = 1:" + std::to_string(r.angles.size()) +
       "] $run using 1:(column(i + 2)) with lines lw 1.5 title sprintf('theta%d', i)\n";
  if (input) {
    const std::string column = std::to_string(r.angles.size() + 3);
    g += "set ylabel " + gnuplot_quoted(r.input_name == "force" ? "force [N]" : r.input_name) + "\nset xlabel 't [s]'\n";
    g += "plot $run using 1:" + column + " with steps lw 1.5 lc rgb '#d62728' title " + gnuplot_quoted(r.input_name) + "\n";
  }
  g += "unset multiplot\nset output\n";
  return g;
}

/// A gnuplot script of measured against simulated positions (`ipend identify --plot`): one panel
/// per coordinate over t [s] (x [m], then θ_1 … θ_N [rad]), the measured samples as a line and
/// the simulated ones (rows of `simulated`, NaN where nothing was simulated) as a second; PNG
/// terminal and output as gnuplot_run_plot's.
inline std::string gnuplot_fit_plot(const std::vector<double>& t, const Eigen::MatrixXd& measured,
                                    const Eigen::MatrixXd& simulated, const PlotOptions& o,
                                    const std::string& png_path) {
  check_plot_options(o);
  const auto samples = static_cast<Eigen::Index>(t.size());
  if (samples == 0 || measured.rows() != samples || simulated.rows() != samples ||
      measured.cols() < 2 || simulated.cols() != measured.cols())
    detail::fail("run", "expected one row of measured and simulated positions per time");
  using detail::gnuplot_quoted;
  std::string g = "# ipend identify: " + std::to_string(samples) + " samples\n";
  g += detail::gnuplot_png_terminal(o, png_path);
  g += "set datafile missing '?'\n$fit << EOD\n";
  for (Eigen::Index k = 0; k < samples; ++k) {
    g += format_number(t[static_cast<std::size_t>(k)]);
    for (Eigen::Index c = 0; c < measured.cols(); ++c) g += " " + format_number(measured(k, c));
    for (Eigen::Index c = 0; c < measured.cols(); ++c)
      g += std::isfinite(simulated(k, c)) ? " " + format_number(simulated(k, c)) : std::string(" ?");
    g += "\n";
  }
  g += "EOD\n";
  const auto nv = static_cast<int>(measured.cols());
  g += "set grid\nset key outside right top\nset lmargin 12\nset rmargin 16\n";
  g += "set multiplot layout " + std::to_string(nv) + ",1 title " + gnuplot_quoted(o.title) + "\n";
  for (int c = 0; c < nv; ++c) {
    const std::string name = c == 0 ? "x" : "theta" + std::to_string(c);
    g += "set ylabel '" + name + (c == 0 ? " [m]'\n" : " [rad]'\n");
    g += c + 1 == nv ? "set xlabel 't [s]'\n" : "unset xlabel\n";
    g += "plot $fit using 1:" + std::to_string(2 + c) + " with lines lw 2 lc rgb '#1f77b4' title 'measured', " +
         "$fit using 1:" + std::to_string(2 + nv + c) + " with lines lw 1 lc rgb '#d62728' title 'simulated'\n";
  }
  g += "unset multiplot\nset output\n";
  return g;
}

}  // namespace ipend
