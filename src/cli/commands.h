// The `hyperrl` subcommands: each file in src/cli defines one add_*_command, registered in
// main.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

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
void add_eval_command(CLI::App& app);    // src/cli/eval.cpp
void add_report_command(CLI::App& app);  // src/cli/report.cpp
void add_trim_command(CLI::App& app);    // src/cli/trim.cpp
void add_train_command(CLI::App& app);   // src/cli/train.cpp
/// The `bench` parent command, created on first call; each area adds its own `bench <what>` to it.
CLI::App* bench_command(CLI::App& app);  // src/cli/bench.cpp
/// The median of a benchmark's trials (the mean of the middle two for an even count).
double median(std::vector<double> v);          // src/cli/bench.cpp
void add_bench_sim_command(CLI::App& app);     // src/cli/bench.cpp
void add_info_command(CLI::App& app);          // src/cli/info.cpp
void add_export_command(CLI::App& app);        // src/cli/export.cpp
void add_bench_policy_command(CLI::App& app);  // src/cli/bench_policy.cpp
void add_bench_ppo_command(CLI::App& app);     // src/cli/bench_ppo.cpp
void add_fly_command(CLI::App& app);           // src/cli/fly.cpp
void add_turbulence_command(CLI::App& app);    // src/cli/turbulence.cpp
void add_simulate_command(CLI::App& app);      // src/cli/simulate.cpp
void add_bench_env_command(CLI::App& app);     // src/cli/bench_env.cpp
void add_bench_train_command(CLI::App& app);   // src/cli/bench_train.cpp
void add_autopilot_command(CLI::App& app);     // src/cli/autopilot.cpp

}  // namespace hyperrl::cli
