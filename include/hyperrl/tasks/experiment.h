// An experiment file: the learner's sections (rl::LearnerConfig) and the tasks' (env:, pendulum:),
// composed into one typed struct. The task registry builds a run's environments from it; the
// learner gets its own sections and the resolved YAML of the whole file. Plain C++ (no torch), so
// the CLI can validate a file without building a model.
#pragma once

#include <string>

#include "hyperrl/config/config.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/pendulum_config.h"
#include "hyperrl/rl/learner_config.h"

namespace hyperrl::tasks {

/// The whole experiment file; its YAML sections in visit() order.
struct ExperimentConfig : rl::LearnerConfig {
  env::EnvConfig env;
  env::PendulumConfig pendulum;

  void visit(config::Visitor& v) {
    v.section("run", run);
    v.section("env", env);
    v.section("model", model);
    v.section("ppo", ppo);
    v.section("pendulum", pendulum);
    v.section("eval", eval);
    if (v.reading() && eval.seed == env.eval_seed)
      v.fail("eval.seed", "must differ from env.eval_seed (" + std::to_string(env.eval_seed) +
                              "): the validation set would be the reported set, got " +
                              std::to_string(eval.seed));
  }
};

}  // namespace hyperrl::tasks
