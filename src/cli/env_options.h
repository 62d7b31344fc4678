// The environment options of every subcommand that builds a flight environment (eval, fly,
// simulate, turbulence, bench env), declared once so they are spelled the same everywhere:
// --env FILE, --set k=v (repeatable; without --env it applies to the defaults) and --seed S.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/env/env_config.h"

namespace hyperrl::cli {

struct EnvOptions {
  std::string file;               // --env: a YAML file with an env: section ("" = the defaults)
  std::vector<std::string> sets;  // --set env.k=v overrides
  int64_t seed = -1;              // --seed; < 0: not given

  /// Adds --env, --set and --seed to `sub`; `seed_help` says what the seed keys in that command.
  void add(CLI::App* sub, const std::string& seed_help);
  /// The env: section of --env (the defaults without it) with every --set applied.
  env::EnvConfig load() const;
};

}  // namespace hyperrl::cli
