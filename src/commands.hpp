// SPDX-License-Identifier: MIT
#pragma once

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <ipend/conditioning.hpp>
#include <ipend/equilibria.hpp>
#include <ipend/json.hpp>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "number_list.hpp"

namespace ipend::cli {

/// The text of a model file, or of standard input for "-". Errors name the file and the reason:
/// "nosuch.json: cannot open: No such file or directory".
inline std::string read_text(const std::string& path) {
  if (path == "-")
    return std::string(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw UsageError(path + ": cannot open: Is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw UsageError(
        path + ": cannot open: " + (errno ? std::strerror(errno) : std::string("unknown reason")));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad() || buffer.bad())
    throw UsageError(
        path + ": cannot read: " + (errno ? std::strerror(errno) : std::string("read error")));
  return buffer.str();
}

/// The model file `path` ("-": standard input), parsed and checked, at most ipend::max_model_links
/// links. Every error names the file.
inline Description load_model(const std::string& path) {
  const std::string text = read_text(path);
  const std::string name = path == "-" ? "<stdin>" : path;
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

/// Throws unless `path` is none of the `inputs` (the same file, however spelled).
inline void refuse_overwrite(const std::string& option, const std::string& path,
                             const std::vector<std::string>& inputs) {
  std::error_code ec;
  for (const std::string& in : inputs)
    if (!in.empty() && std::filesystem::exists(path, ec) &&
        std::filesystem::equivalent(path, in, ec))
      throw UsageError(option + ": " + path + " is an input file; refusing to overwrite it");
}

/// Writes a file through `write(stream)` to a temporary name in the same folder, then renames it
/// to `path`: a failure (an exception from `write`, a full disk) leaves no file and no
/// half-written one. `option` names the command-line option in errors; `inputs` are files the
/// output must not replace.
template <typename Write>
void write_file_atomically(const std::string& option, const std::string& path,
                           const std::vector<std::string>& inputs, Write&& write) {
  namespace fs = std::filesystem;
  std::error_code ec;
  refuse_overwrite(option, path, inputs);
  const std::string temporary = path + ".partial";
  {
    std::ofstream out(temporary, std::ios::binary);
    if (!out) throw UsageError(option + ": " + path + ": cannot write: " + std::strerror(errno));
    try {
      write(out);
      out.flush();
      if (!out) throw std::runtime_error(path + ": writing failed");
    } catch (...) {
      out.close();
      std::remove(temporary.c_str());
      throw;
    }
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::remove(temporary.c_str());
    throw UsageError(option + ": " + path + ": cannot write: " + ec.message());
  }
}

}  // namespace ipend::cli
