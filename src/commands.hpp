// SPDX-License-Identifier: MIT
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "number_list.hpp"

namespace ipend::cli {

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
