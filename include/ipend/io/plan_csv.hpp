// SPDX-License-Identifier: MIT
#pragma once

/// The plan file: a Plan (control/plan.hpp) as CSV, one row per sample, in csv.hpp's dialect.

#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "ipend/control/plan.hpp"
#include "ipend/core/check.hpp"
#include "ipend/io/csv.hpp"
#include "ipend/model/coordinates.hpp"

namespace ipend {

/// The plan's CSV columns: t,x,theta1..thetaN,x_dot,theta1_dot..thetaN_dot,u,k0..k{2N+1}.
inline std::vector<std::string> plan_columns(int links) {
  std::vector<std::string> c{"t"};
  for (const std::string& s : state_names(links)) c.push_back(s);
  c.push_back("u");
  for (int i = 0; i < 2 * (links + 1); ++i) c.push_back("k" + std::to_string(i));
  return c;
}

/// Writes the plan as CSV (shortest round-trip numbers; t_k = t0 + k dt), header row first.
inline void write_plan(std::ostream& out, const Plan& plan) {
  const std::vector<std::string> c = plan_columns(plan.links);
  std::string line;
  for (std::size_t i = 0; i < c.size(); ++i) (line += i ? "," : "") += c[i];
  out << line << '\n';
  for (Eigen::Index k = 0; k < plan.rows(); ++k) {
    line = format_number(plan.time(k));
    for (Eigen::Index i = 0; i < plan.z.rows(); ++i) (line += ',') += format_number(plan.z(i, k));
    (line += ',') += format_number(plan.u(k));
    for (Eigen::Index i = 0; i < plan.K.cols(); ++i) (line += ',') += format_number(plan.K(k, i));
    out << line << '\n';
  }
}

/// Reads a plan written by write_plan for a model with `links` links and input bound u_max.
/// `source` names the input in errors: "plan.csv:3: k2: 'nan' is not a finite number",
/// "plan.csv: expected 12 columns (t,x,theta1,...), got 10". The header must be
/// plan_columns(links) exactly; only the link count is checked, not that the plan was made for
/// this model. The sample time is that of the first two rows (a step or a time t0 + k dt that
/// overflows a double is refused); every row must follow it (t_k = t0 + k dt to 1e-9 relative).
/// The CSV dialect is csv.hpp's (a byte order mark, CRLF, blank lines and blanks around cells are
/// accepted; cells are numbers in numbers.hpp's syntax).
inline Plan read_plan(std::istream& in, int links, double u_max, const std::string& source) {
  const std::vector<std::string> c = plan_columns(links);
  auto error = [&](const std::string& what) { detail::fail(source, what); };
  std::string line;
  long number = 0;
  if (!csv::next_line(in, line, number)) error("empty file, expected the header row");
  const std::vector<std::string> header = csv::split(line);
  if (header != c)
    error("expected " + std::to_string(c.size()) + " columns (" + csv::join(c, c.size()) +
          ") for a " + std::to_string(links) + "-link model, got " + std::to_string(header.size()) +
          " (" + csv::shown(line) + ")");
  std::vector<std::vector<double>> rows;
  std::vector<long> line_of;
  while (csv::next_line(in, line, number)) {
    if (csv::blank(line)) continue;
    const std::vector<std::string> cells = csv::split(line);
    csv::require_fields(source, number, cells, c.size());
    std::vector<double> row(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i)
      row[i] = csv::number(source, number, c[i], cells[i]);
    rows.push_back(std::move(row));
    line_of.push_back(number);
  }
  if (in.bad()) error("read error");
  if (rows.size() < 2)
    error("needs at least 2 rows to define the sample time, got " + std::to_string(rows.size()));
  const int nz = 2 * (links + 1);
  Plan plan;
  plan.links = links;
  plan.u_max = u_max;
  plan.t0 = rows[0][0];
  plan.dt = rows[1][0] - rows[0][0];
  if (!(plan.dt > 0))
    detail::fail(
        csv::where(source, line_of[1]) + ": t",
        "must increase, got " + format_number(rows[1][0]) + " after " + format_number(rows[0][0]));
  // Two finite times can be a step that overflows (-1e308, then 1e308): dt would be inf.
  if (!std::isfinite(plan.dt))
    detail::fail(csv::where(source, line_of[1]) + ": t",
                 "the step from " + format_number(rows[0][0]) + " to " + format_number(rows[1][0]) +
                     " overflows a double");
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  plan.maneuver_rows = static_cast<int>(n);
  plan.z.resize(nz, n);
  plan.u.resize(n);
  plan.K.resize(n, nz);
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::vector<double>& r = rows[static_cast<std::size_t>(k)];
    const double t = plan.time(k);
    // An overflowing t0 + k dt is refused by name: the grid test would pass it (inf > inf).
    if (!std::isfinite(t))
      detail::fail(csv::where(source, line_of[static_cast<std::size_t>(k)]) + ": t",
                   "t0 + k dt overflows a double (t0 = " + format_number(plan.t0) +
                       ", dt = " + format_number(plan.dt) + ")");
    if (std::abs(r[0] - t) > 1e-9 * std::max(1.0, std::abs(t)))
      detail::fail(csv::where(source, line_of[static_cast<std::size_t>(k)]) + ": t",
                   format_number(r[0]) + " is off the sample grid t0 + k dt = " + format_number(t));
    for (int i = 0; i < nz; ++i) plan.z(i, k) = r[static_cast<std::size_t>(1 + i)];
    plan.u(k) = r[static_cast<std::size_t>(1 + nz)];
    for (int i = 0; i < nz; ++i) plan.K(k, i) = r[static_cast<std::size_t>(2 + nz + i)];
  }
  return plan;
}

}  // namespace ipend
