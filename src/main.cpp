// SPDX-License-Identifier: MIT
// The ipend command-line tool: parses arguments, runs the chosen subcommand, reports errors.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>

#include "commands.hpp"

#ifndef IPEND_VERSION
#define IPEND_VERSION "unknown"
#endif

namespace {

/// Levenshtein distance: the number of single-character edits from a to b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// CLI11's message in the CLI's words: an option given more than once ("--q: At Most 1
/// required but received 2") is "--q: given 2 times; give it once"; others as they are.
std::string parse_error_message(const std::string& what) {
  const std::string at_most = ": At Most 1 required but received ";
  const std::size_t at = what.find(at_most);
  if (at == std::string::npos) return what;
  const std::string count = what.substr(at + at_most.size());
  return what.substr(0, at) + ": given " + count + " times; give it once";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ipend: exact equations of motion and experiments for a cart carrying n pendulum links"};
  app.name("ipend");  // "Usage: ipend …" in every help, however the program was started
  app.set_version_flag("--version", std::string("ipend ") + IPEND_VERSION);
  app.footer("Run `ipend <command> --help` (or `ipend help <command>`) for a command's options.");
  std::vector<ipend::cli::Command> commands = ipend::cli::registry();
  std::sort(
      commands.begin(), commands.end(),
      [](const ipend::cli::Command& a, const ipend::cli::Command& b) { return a.name < b.name; });
  // An unknown first word is named, with the closest command, before CLI11 sees it.
  if (argc > 1 && argv[1][0] != '-' && std::strcmp(argv[1], "help") != 0) {
    const std::string word = argv[1];
    const auto known = std::find_if(commands.begin(), commands.end(),
                                    [&](const ipend::cli::Command& c) { return c.name == word; });
    if (known == commands.end()) {
      std::string closest;
      std::size_t best = std::string::npos;
      for (const ipend::cli::Command& c : commands)
        if (edit_distance(word, c.name) < best) {
          best = edit_distance(word, c.name);
          closest = c.name;
        }
      std::cerr << "ipend: unknown command '" << ipend::shown(word) << "'"
                << (best <= 3 ? "; did you mean '" + closest + "'?" : std::string())
                << " (`ipend --help` lists the commands)\n";
      return 2;
    }
  }
  std::vector<std::pair<CLI::App*, std::function<void()>>> actions;
  for (const ipend::cli::Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    actions.emplace_back(sub, c.setup(*sub));
  }
  // `ipend help [command]` before CLI11's parse (which would take the command's name as that
  // command and ask for its arguments).
  app.add_subcommand("help", "Print this help, or a command's: ipend help simulate");
  if (argc > 1 && std::strcmp(argv[1], "help") == 0) {
    if (argc == 2) {
      std::cout << app.get_formatter()->make_help(&app, "ipend", CLI::AppFormatMode::Normal);
      return 0;
    }
    for (auto& [sub, action] : actions)
      if (sub->get_name() == argv[2]) {
        std::cout << sub->get_formatter()->make_help(sub, "ipend " + sub->get_name(),
                                                     CLI::AppFormatMode::Normal);
        return 0;
      }
    std::cerr << "ipend: help: unknown command '" << ipend::shown(argv[2])
              << "' (`ipend --help` lists the commands)\n";
    return 2;
  }
  if (argc == 1) {
    std::cerr << "ipend: a command is required (`ipend --help` lists them)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion&) {
    std::cout << "ipend " << IPEND_VERSION << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "ipend: " << parse_error_message(e.what()) << "\n";
    return 2;
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) {
        action();
        // Whatever the command printed reached standard output: a failed write (a full disk,
        // /dev/full) is an error, never a silent exit 0.
        errno = 0;
        std::cout.flush();
        if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
          throw std::runtime_error(sub->get_name() + ": cannot write to standard output" +
                                   (errno ? std::string(": ") + std::strerror(errno) : std::string()));
      }
  } catch (const std::bad_alloc&) {
    std::cerr << "ipend: out of memory: the model or an option is too large for this machine "
                 "(docs/CLI.md, \"Model size\")\n";
    return 2;
  } catch (const std::length_error&) {
    std::cerr << "ipend: out of memory: the model or an option is too large for this machine "
                 "(docs/CLI.md, \"Model size\")\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ipend: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
