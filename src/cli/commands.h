// The `hyperrl` subcommands: each file in src/cli defines one add_*_command, registered in main.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace hyperrl::cli {

/// Global options every subcommand may read (set by main before the callback runs).
struct Globals {
  std::string log_level = "info";
  std::function<int()> action;  // what the chosen subcommand does; run by main after parsing
};
Globals& globals();

/// Makes `action` the program's work when subcommand `sub` is chosen. The action runs after all
/// options are parsed and logging is set up; it returns the exit code and may throw hyperrl::Error.
inline void on_run(CLI::App* sub, std::function<int()> action) {
  sub->callback([action] { globals().action = action; });
}

void add_config_command(CLI::App& app);

}  // namespace hyperrl::cli
