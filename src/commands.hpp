// SPDX-License-Identifier: MIT
#pragma once

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <ipend/algorithm/conditioning.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/io/json.hpp>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "files.hpp"
#include "number_list.hpp"

namespace ipend::cli {

/// The model file `path` ("-": standard input), read through read_text's cap, parsed and checked,
/// at most ipend::max_model_links links. Every error names the file. (The library's
/// ipend::load_model opens a path only, without the cap and the link limit.)
inline Description read_model(const std::string& path) {
  const std::string text = read_text(path, FileKind::model);
  const std::string name = input_name(path);
  Description d;
  try {
    d = parse_model(parse_json(text));
  } catch (const std::exception& e) {
    throw UsageError(name + ": " + e.what());
  }
  if (d.links.size() > static_cast<std::size_t>(max_model_links))
    throw UsageError(name + ": links: " + std::to_string(d.links.size()) + " links; at most " +
                     std::to_string(max_model_links) + " (docs/CLI.md, \"Model size\")");
  return d;
}

/// "x and 2 angles" / "the rates of x and 1 angle": what a vector of n + 1 entries holds.
inline std::string state_contents(int links, bool rates) {
  return std::string(rates ? "the rates of x and " : "x and ") + std::to_string(links) +
         (links == 1 ? " angle" : " angles");
}

/// Throws "<option>: expected <count> numbers (<what>), got <size>" unless v has count entries.
inline void require_size(const std::string& option, const Eigen::VectorXd& v, Eigen::Index count,
                         const std::string& what) {
  if (v.size() != count)
    throw UsageError(option + ": expected " + std::to_string(count) + " numbers (" + what +
                     "), got " + std::to_string(v.size()));
}

/// Throws "<option>: entry i must be >= 0 (a variance), got x" (> 0 with `positive`) for the
/// first entry of v that is not.
inline void check_variances(const std::string& option, const Eigen::VectorXd& v, bool positive) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (positive ? !(v(i) > 0) : v(i) < 0)
      throw UsageError(option + ": entry " + std::to_string(i) + (positive ? " must be > 0" : " must be >= 0") +
                       " (a variance), got " + format_number(v(i)));
}

/// The variances of `option`: `count` numbers (`what` says which), each >= 0, or > 0 with
/// `positive` ("--process-noise: entry 2 must be >= 0 (a variance), got -1").
inline Eigen::VectorXd variances(const std::string& option, const std::string& text, Eigen::Index count,
                                 const std::string& what, bool positive) {
  const Eigen::VectorXd v = parse_number_list(option, text);
  require_size(option, v, count, what);
  check_variances(option, v, positive);
  return v;
}

/// True when `text` is meant as an equilibrium name ("upright", "up-down", …), not numbers.
inline bool is_equilibrium_name(const std::string& text) {
  if (text.empty() || text.find("pi") != std::string::npos) return false;
  for (const char c : text)
    if (!((c >= 'a' && c <= 'z') || c == '-')) return false;
  return text.find_first_not_of('-') != std::string::npos;
}

/// Positions q from an option: an equilibrium name (`upright`, `downward`, `up-down`, … in the
/// model's frame) or n + 1 numbers. `name` receives the equilibrium's name, or "".
template <typename Model>
Eigen::VectorXd positions(const Model& model, const std::string& option, const std::string& text,
                          std::string* name = nullptr) {
  const int n = model.links();
  if (name) name->clear();
  if (is_equilibrium_name(text)) {
    try {
      const std::vector<bool> up = parse_equilibrium_name(text, n, option);
      if (name) *name = equilibrium_name(up);
      return equilibrium_state(model, up);
    } catch (const InvalidArgument& e) {
      throw UsageError(e.what());
    }
  }
  const Eigen::VectorXd q = parse_number_list(option, text);
  require_size(option, q, n + 1, state_contents(n, false));
  return q;
}

/// Velocities v from an option: n + 1 numbers.
inline Eigen::VectorXd rates(int links, const std::string& option, const std::string& text) {
  const Eigen::VectorXd v = parse_number_list(option, text);
  require_size(option, v, links + 1, state_contents(links, true));
  return v;
}

/// Replaces every -0.0 in j by 0.0 (JSON readers and people take "-0.0" for a sign error).
template <typename Json>
void clear_negative_zeros(Json& j) {
  if (j.is_number_float()) {
    if (j.template get<double>() == 0.0) j = 0.0;
  } else if (j.is_structured()) {
    for (auto& e : j) clear_negative_zeros(e);
  }
}

/// The JSON text of j without -0.0: one line, or indented by 2 with `pretty`.
template <typename Json>
std::string json_text(Json j, bool pretty) {
  clear_negative_zeros(j);
  return j.dump(pretty ? 2 : -1);
}

/// Bytes above which a command asks before printing to a terminal (see warn_large_output).
constexpr std::size_t large_output_bytes = 4u << 20;

/// When stdout is a terminal and `bytes` > large_output_bytes, one warning line on stderr
/// (the output is printed all the same): "ipend eval: printing 545 MB to the terminal; <hint>".
inline void warn_large_output(const std::string& command, std::size_t bytes,
                              const std::string& hint) {
  if (bytes <= large_output_bytes || isatty(fileno(stdout)) == 0) return;
  std::fprintf(stderr, "ipend %s: printing %.0f MB to the terminal; %s\n", command.c_str(),
               static_cast<double>(bytes) / 1e6, hint.c_str());
}

/// One warning line on stderr when `estimate` (mass_matrix_condition_estimate at the state
/// `where` names) is above mass_matrix_condition_threshold; the command goes on, its output and
/// exit code unchanged: "ipend eval: warning: M(q) is ill-conditioned at --q (condition estimate
/// 3.6e+15 > 1e+12): qdd may have no correct digits (docs/MODEL_FILES.md, …)".
inline void warn_ill_conditioned(const std::string& command, double estimate,
                                 const std::string& where) {
  if (!(estimate > mass_matrix_condition_threshold)) return;
  std::fprintf(stderr, "ipend %s: warning: %s\n", command.c_str(),
               ill_conditioned_message(estimate, " " + where).c_str());
}

/// Throws "the result <name> is not finite: <why>" unless x is finite. Finite arguments can
/// still overflow; `why` is `otherwise` ("the state or force is too large for double
/// precision"), unless the model's own terms overflow at q: M(q) and the gravity forces depend
/// on the state only through sin and cos of the angles, so when they are not finite the model's
/// numbers are to blame (masses and lengths of 1e300), not the state.
template <typename Matrix>
void require_finite_result(const Model<double>& model, const Eigen::VectorXd& q, const Matrix& x,
                           const std::string& name, const std::string& otherwise) {
  if (x.allFinite()) return;
  Data<double> data(model);
  const bool model_overflows = !mass_matrix(model, data, q).allFinite() ||
                               !gravity_forces(model, data, q).allFinite();
  throw UsageError("the result " + name + " is not finite: " +
                   (model_overflows ? std::string("the model's masses, lengths or inertias are too "
                                                  "large for double precision (M(q) or the "
                                                  "gravity forces overflow)")
                                    : otherwise));
}

/// A subcommand: `setup` adds its options to the subcommand App and returns the action run
/// when that subcommand was chosen.
struct Command {
  std::string name;
  std::string help;
  std::function<std::function<void()>(CLI::App&)> setup;
};

inline std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

/// Registers a command at static-initialisation time: `static Registration reg{{...}};`.
struct Registration {
  explicit Registration(Command c) { registry().push_back(std::move(c)); }
};

/// The library's error `e` ("dt: must be > 0, got 0") as a UsageError naming the command-line
/// option for its field instead ("--sample-time: must be > 0, got 0"): `fields` maps field names to
/// options; an error of another field is kept as it is.
inline UsageError option_error(const std::exception& e,
                               const std::vector<std::pair<std::string, std::string>>& fields) {
  const std::string what = e.what();
  const std::size_t colon = what.find(':');
  if (colon != std::string::npos)
    for (const auto& [field, option] : fields)
      if (what.compare(0, colon, field) == 0) return UsageError(option + what.substr(colon));
  return UsageError(what);
}

/// The text CLI11 reads back to exactly x: hexadecimal ("%a"). CLI11 2.1 converts an option's
/// text with strtold and then casts to double, which rounds twice: for about one double in 10^4
/// the shortest decimal text comes back one ulp off (-1.706777165336792e-07 gave
/// -1.7067771653367921e-07; fuzz_cli_inputs). The 53 bits of a hexadecimal double fit in any
/// long double, so neither step rounds.
inline std::string exact_text(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", x);
  return buf;
}

/// Makes a real-number option read its text in the one number syntax (ipend/io/numbers.hpp,
/// docs/CLI.md "Numbers and lists": a decimal or a multiple of pi; never inf, nan, hexadecimal or
/// out of range) before CLI11 stores it: `real(app.add_option("--u-max", o.u_max, "..."))`. The
/// option then holds exactly the double parse_number read (handed to CLI11 as exact_text).
/// A bad value is one line naming the option: "--u-max: 'inf' is not a finite number".
inline CLI::Option* real(CLI::Option* option) {
  const std::string name = option->get_name();
  option->transform(CLI::Validator(
      [name](std::string& text) {
        try {
          text = exact_text(parse_number(name, text));
          return std::string();
        } catch (const UsageError& e) {
          return std::string(e.what()).substr(name.size() + 2);  // CLI11 prefixes "name: "
        }
      },
      "NUMBER"));
  return option;
}

/// Makes a whole-number option read its text as real() does and then require a whole number in
/// [-2^31, 2^31) ("--width: '2.5' is not a whole number"), so "1e3" is 1000 and "0x10" an error.
inline CLI::Option* whole(CLI::Option* option) {
  const std::string name = option->get_name();
  option->transform(CLI::Validator(
      [name](std::string& text) {
        double x = 0.0;
        try {
          x = parse_number(name, text);
        } catch (const UsageError& e) {
          return std::string(e.what()).substr(name.size() + 2);
        }
        // [-2^31, 2^31): -2147483648 is an int too (|x| < 2^31 refused it)
        if (x != std::floor(x) || !(x >= -2147483648.0 && x < 2147483648.0))
          return "'" + shown(text) + "' is not a whole number" +
                 (x == std::floor(x) ? std::string(" in the range of an int") : std::string());
        text = std::to_string(static_cast<long>(x));
        return std::string();
      },
      "INTEGER"));
  return option;
}

/// Refuses two inputs that are both standard input ("-"): each (option, path) pair names one.
inline void one_standard_input(const std::vector<std::pair<std::string, std::string>>& inputs) {
  const std::pair<std::string, std::string>* first = nullptr;
  for (const auto& in : inputs) {
    if (in.second != "-") continue;
    if (first)
      throw UsageError(in.first + ": '-' is standard input, which " + first->first +
                       " already reads; give one of them as a file");
    first = &in;
  }
}

}  // namespace ipend::cli
