// The environment options shared by the env-building subcommands (env_options.h).
#include "env_options.h"

namespace hyperrl::cli {

void EnvOptions::add(CLI::App* sub, const std::string& seed_help) {
  sub->add_option("--env", file,
                  "YAML file whose env: section configures the environment (default: the "
                  "built-in defaults, `hyperrl config --defaults env`)");
  sub->add_option("--set", sets,
                  "override an env key, with or without --env: --set env.wind.enabled=false "
                  "(repeatable)");
  sub->add_option("--seed", seed, seed_help)->check(CLI::NonNegativeNumber);
}

env::EnvConfig EnvOptions::load() const {
  if (file.empty() && sets.empty()) return env::EnvConfig{};
  return env::load_env_config(file, sets, env::EnvSection::kRequired);
}

}  // namespace hyperrl::cli
