// SPDX-License-Identifier: MIT
// The ipend command-line tool: parses arguments, runs the chosen subcommand, reports errors.
#include <algorithm>
#include <exception>
#include <iostream>
#include <memory>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ipend: exact equations of motion and experiments for a cart carrying n pendulum links"};
  app.require_subcommand(1);
  std::vector<ipend::cli::Command> commands = ipend::cli::registry();
  std::sort(commands.begin(), commands.end(),
            [](const ipend::cli::Command& a, const ipend::cli::Command& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<void()>>> actions;
  for (const ipend::cli::Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    actions.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "ipend: " << e.what() << "\n";
    return 2;
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) action();
  } catch (const std::exception& e) {
    std::cerr << "ipend: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
