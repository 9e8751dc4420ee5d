// SPDX-License-Identifier: MIT
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace ipend::cli {

/// Bad command-line input: main prints "ipend: <what>" on one line and exits with code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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

}  // namespace ipend::cli
