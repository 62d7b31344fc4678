// The task registry: builds a run's environments from its experiment config (run.task), so the
// learner sees only the VecEnv interface. Plain C++.
#pragma once

#include "hyperrl/rl/experiment.h"
#include "hyperrl/rl/trainer.h"

namespace hyperrl::cli {

/// The training env (ppo.n_envs rows on run.train_set()) and, when ppo.eval_every > 0, the
/// validation env (eval.episodes rows on eval.validation_set(); flight: mode "eval", sharing the
/// training env's solved trims).
rl::TrainEnvs make_train_envs(const rl::ExperimentConfig& cfg);

}  // namespace hyperrl::cli
