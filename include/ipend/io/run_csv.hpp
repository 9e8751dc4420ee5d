// SPDX-License-Identifier: MIT
#pragma once

/// The one reader of a recorded run's CSV (ipend simulate's, a swing-up plan, a rig's log): the
/// columns read by name from the header, in any order, other columns ignored, the dialect
/// csv.hpp's. Required t, x, theta1 … thetaN; optional the rates x_dot, theta1_dot …
/// thetaN_dot (all or none) and the input (`force`, or `u`: a plan's, or the cart acceleration
/// of an acceleration-input model). Angles are unwrapped (a jump of more than π between samples
/// is taken as an encoder's wrap), t must increase strictly.

#include <cmath>
#include <cstddef>
#include <istream>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/estimation/measured_run.hpp"
#include "ipend/io/csv.hpp"

namespace ipend {

/// Which columns read_measured_run reads besides t, x and the angles.
enum class RunInput {
  none,          ///< no input column
  force,         ///< `force` (a simulate CSV's), or `u`; required
  acceleration,  ///< `u`, the cart acceleration [m/s²]; optional
  any,           ///< `force`, else `u`, if either is there (for a plot; rates not read)
};

/// Reads a run CSV into a MeasuredRun named `source` (the start of every error message, with the
/// line: "run.csv:4: theta1: 'a' is not a number"). `links` ≥ 0 demands exactly that many angle
/// columns (−1: as many as theta1, theta2, … are present); `unwrap` removes encoder wraps.
/// Throws InvalidArgument for a missing or repeated column, rate columns given in part, a field
/// that is not a finite number, a t that does not increase, no samples.
inline MeasuredRun read_measured_run(std::istream& in, const std::string& source, int links,
                                     RunInput input, bool unwrap = true) {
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
  const int nv = found + 1;
  // The rates: every one of x_dot, theta1_dot … or none.
  std::vector<std::string> rate_names{"x_dot"};
  for (int i = 1; i <= found; ++i) rate_names.push_back("theta" + std::to_string(i) + "_dot");
  int rates_present = 0;
  for (const std::string& n : rate_names) rates_present += index(n) >= 0 ? 1 : 0;
  const bool rate_columns = input != RunInput::none && input != RunInput::any;
  if (rate_columns && rates_present > 0 && rates_present < nv)
    for (const std::string& n : rate_names)
      if (index(n) < 0)
        fail(source, "has " + std::to_string(rates_present) + " of the " + std::to_string(nv) +
                         " rate columns but no " + n + " (give x_dot, theta1_dot, ... all or none)");
  const bool rates = rate_columns && rates_present == nv;
  if (rates)
    for (const std::string& n : rate_names) names.push_back(n);
  std::string input_name;
  if (input == RunInput::force) {
    input_name = index("force") >= 0 ? "force" : "u";
    if (index(input_name) < 0)
      fail(source, "no input column force (or u) in the header; the model's input is the cart "
                   "force" + got);
  } else if (input == RunInput::acceleration && index("u") >= 0) {
    input_name = "u";
  } else if (input == RunInput::any) {
    input_name = index("force") >= 0 ? "force" : index("u") >= 0 ? "u" : "";
  }
  if (!input_name.empty()) names.push_back(input_name);
  std::vector<std::size_t> columns;
  for (const std::string& n : names) columns.push_back(static_cast<std::size_t>(index(n)));

  std::vector<std::vector<double>> values(names.size());
  while (csv::next_line(in, line, number)) {
    if (csv::blank(line)) continue;
    const std::vector<std::string> f = csv::split(line);
    csv::require_fields(source, number, f, header.size());
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const double v = csv::number(source, number, names[k], f[columns[k]]);
      if (k == 0 && !values[0].empty() && !(v > values[0].back()))
        fail(csv::where(source, number) + ": t", "must be greater than the previous time " +
                                                     format_number(values[0].back()) + ", got " +
                                                     format_number(v));
      values[k].push_back(v);
    }
  }
  if (in.bad()) fail(source, "read error");
  if (values[0].empty()) fail(source, "no samples after the header");

  MeasuredRun run;
  run.name = source;
  run.input_column = input_name;
  run.t = values[0];
  const auto samples = static_cast<Eigen::Index>(run.t.size());
  run.q.resize(samples, nv);
  for (int c = 0; c < nv; ++c)
    for (Eigen::Index k = 0; k < samples; ++k) run.q(k, c) = values[static_cast<std::size_t>(1 + c)][static_cast<std::size_t>(k)];
  if (unwrap) unwrap_angles(run.q);
  if (rates) {
    run.v.resize(samples, nv);
    for (int c = 0; c < nv; ++c)
      for (Eigen::Index k = 0; k < samples; ++k)
        run.v(k, c) = values[static_cast<std::size_t>(1 + nv + c)][static_cast<std::size_t>(k)];
  }
  if (!input_name.empty())
    run.u = Eigen::Map<const Eigen::VectorXd>(values.back().data(), samples);
  return run;
}

}  // namespace ipend
