// The `hyperrl` executable: CLI11 subcommands, one file each in src/cli. Errors a user can fix
// (hyperrl::Error) are printed as one message with exit code 2; anything else is an internal error.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "hyperrl/core/allocator.h"
#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/log.h"
#include "hyperrl/core/version.h"

namespace hyperrl::cli {
Globals& globals() {
  static Globals g;
  return g;
}
}  // namespace hyperrl::cli

int main(int argc, char** argv) {
  hyperrl::tune_allocator();
  // One BLAS thread: torch intra-op threads and our workers are the only parallelism.
  // OpenBLAS has read its environment before main(): its own API sets the count that holds.
  setenv("OPENBLAS_NUM_THREADS", "1", 0);
  setenv("OMP_NUM_THREADS", "1", 0);
  hyperrl::set_blas_threads(1);

  namespace cli = hyperrl::cli;
  CLI::App app{"hyperrl: hypernetwork-conditioned RL for fault-tolerant fixed-wing flight control"};
  app.set_version_flag("--version", std::string("hyperrl ") + HYPERRL_VERSION);
  app.add_option("--log-level", cli::globals().log_level, "trace|debug|info|warn|error|off")
      ->capture_default_str();
  app.require_subcommand(0, 1);
  app.fallthrough();

  cli::add_config_command(app);
  cli::add_eval_command(app);
  cli::add_report_command(app);
  cli::add_trim_command(app);
  cli::add_train_command(app);
  cli::add_bench_sim_command(app);
  cli::add_info_command(app);
  cli::add_export_command(app);
  cli::add_bench_policy_command(app);
  cli::add_bench_ppo_command(app);
  cli::add_bench_train_command(app);
  cli::add_fly_command(app);
  cli::add_turbulence_command(app);
  cli::add_simulate_command(app);
  cli::add_bench_env_command(app);
  cli::add_autopilot_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!cli::globals().action) {
    std::cout << app.help();
    return 0;
  }
  try {
    hyperrl::log::setup(cli::globals().log_level);
    spdlog::debug("BLAS: {}", hyperrl::describe_blas());
    return cli::globals().action();
  } catch (const hyperrl::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // a path the user gave that the OS cannot follow (a symlink loop, a permission, a name too
    // long): the path and the OS's reason, as for any other bad input
    std::cerr << "error: cannot use '" << e.path1().string() << "'"
              << (e.path2().empty() ? "" : " (or '" + e.path2().string() + "')") << ": "
              << e.code().message() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 3;
  }
}
