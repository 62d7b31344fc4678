// `hyperrl config FILE [--set k=v]...`: validates an experiment file and prints it fully resolved.
#include <iostream>

#include "commands.h"
#include "experiment.h"

namespace hyperrl::cli {

void add_config_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("config", "Validate an experiment file and print the resolved config");
  sub->add_option("file", o->file, "experiment YAML")->required();
  sub->add_option("--set", o->sets, "override a key: --set ppo.gamma=0.98 (repeatable)");
  on_run(sub, [o] {
    const auto cfg = config::load_file<ExperimentConfig>(o->file, o->sets);
    std::cout << config::to_yaml(cfg);
    return 0;
  });
}

}  // namespace hyperrl::cli
