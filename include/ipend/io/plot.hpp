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

namespace ipend {

/// The plotted columns of a run: times t_k [s], cart positions x_k [m] and, per link i, the
/// angles θ_i(t_k) [rad] (angles[i - 1]), one entry per sample.
struct RunSeries {
  std::vector<double> t, x;
  std::vector<std::vector<double>> angles;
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
/// mark are skipped. Throws
/// InvalidArgument starting with `source` (and the line): a missing column ("run.csv: no column
/// t in the header …"), a field that is not a number ("run.csv:4: theta1: 'a' is not a number"),
/// no samples. The CSV dialect is csv.hpp's.
inline RunSeries read_run_series(std::istream& in, const std::string& source, int links = -1) {
  using detail::fail;
  std::string line;
  long number = 0;
  if (!csv::next_line(in, line, number))
    fail(source, "empty file (expected a CSV header t,x,theta1,...)");
  const std::vector<std::string> header = csv::split(line);
  const auto index = [&](const std::string& name) -> long {
    long at = -1;
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) {
        if (at >= 0) fail(source, "column " + name + " appears twice in the header");
        at = static_cast<long>(c);
      }
    return at;
  };
  const std::string got = ", got \"" + csv::shown(line) + "\"";
  std::vector<std::string> names{"t", "x"};
  for (const std::string& n : names)
    if (index(n) < 0)
      fail(source, "no column " + n + " in the header (expected a CSV of ipend simulate: " +
                       "t,x,theta1,...)" + got);
  int found = 0;
  while (index("theta" + std::to_string(found + 1)) >= 0) ++found;
  if (found == 0) fail(source, "no column theta1 in the header" + got);
  if (links >= 0 && found != links)
    fail(source, "expected " + std::to_string(links) + " angle columns theta1..theta" +
                     std::to_string(links) + " (the model's links), got " + std::to_string(found));
  for (int i = 1; i <= found; ++i) names.push_back("theta" + std::to_string(i));
  std::vector<std::size_t> columns;
  for (const std::string& n : names) columns.push_back(static_cast<std::size_t>(index(n)));

  RunSeries r;
  r.angles.resize(static_cast<std::size_t>(found));
  while (csv::next_line(in, line, number)) {
    if (csv::blank(line)) continue;
    const std::vector<std::string> f = csv::split(line);
    csv::require_fields(source, number, f, header.size());
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const double v = csv::number(source, number, names[k], f[columns[k]]);
      if (k == 0) {
        if (!r.t.empty() && !(v > r.t.back()))
          fail(csv::where(source, number) + ": t", "must be greater than the previous time " +
                                                       format_number(r.t.back()) + ", got " +
                                                       format_number(v));
        r.t.push_back(v);
      } else if (k == 1) {
        r.x.push_back(v);
      } else {
        r.angles[k - 2].push_back(v);
      }
    }
  }
  if (in.bad()) fail(source, "read error");
  if (r.t.empty()) fail(source, "no samples after the header");
  return r;
}

/// A gnuplot script that writes the run to `png_path` (empty: gnuplot's standard output, as `ipend
/// plot` uses it; a name with a control byte is refused) as a PNG of o.width × o.height pixels:
/// the pngcairo terminal when this gnuplot has it (GPVAL_TERMINALS), else the libgd png one;
/// two panels over t [s], above x [m] and below θ_1 … θ_N (one curve each, keyed theta1 …);
/// the data inline (a datablock), so the script is the only file gnuplot reads.
inline std::string gnuplot_run_plot(const RunSeries& r, const PlotOptions& o,
                                    const std::string& png_path) {
  check_plot_options(o);
  if (r.t.empty() || r.x.size() != r.t.size() || r.angles.empty())
    detail::fail("run", "expected samples of t, x and at least one angle");
  for (const std::vector<double>& a : r.angles)
    if (a.size() != r.t.size()) detail::fail("run", "expected one angle per time in every column");
  using detail::gnuplot_quoted;
  const std::string size = std::to_string(o.width) + "," + std::to_string(o.height);
  std::string g;
  g += "# ipend plot: " + std::to_string(r.t.size()) + " samples, " +
       std::to_string(r.angles.size()) + " angles\n";
  g += "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
       "  set terminal pngcairo size " +
       size +
       " font 'sans,10' noenhanced\n"
       "} else {\n"
       "  set terminal png size " +
       size +
       " noenhanced\n"
       "}\n";
  g += detail::gnuplot_set_output(png_path, "png_path");
  g += "$run << EOD\n";
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    g += format_number(r.t[k]) + " " + format_number(r.x[k]);
    for (const std::vector<double>& a : r.angles) g += " " + format_number(a[k]);
    g += "\n";
  }
  g += "EOD\n";
  g += "set grid\nset key outside right top\nset lmargin 12\nset rmargin 16\n";
  g += "set multiplot layout 2,1 title " + gnuplot_quoted(o.title) + "\n";
  g += "set ylabel 'x [m]'\nunset xlabel\n";
  g += "plot $run using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'x'\n";
  g += "set ylabel " + gnuplot_quoted(o.angle_label) + "\nset xlabel 't [s]'\n";
  g += "plot for [i = 1:" + std::to_string(r.angles.size()) +
       "] $run using 1:(column(i + 2)) with lines lw 1.5 title sprintf('theta%d', i)\n";
  g += "unset multiplot\nset output\n";
  return g;
}

}  // namespace ipend
