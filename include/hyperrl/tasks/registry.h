// The task registry: builds a run's environments from its experiment config (run.task), and the
// Trainer of a new or resumed run, so the learner sees only the VecEnv interface and its own
// config sections. Plain C++.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hyperrl/rl/trainer.h"
#include "hyperrl/tasks/experiment.h"

namespace hyperrl::tasks {

/// The experiment in `file` with `overrides` applied; an empty `file` is the built-in
/// experiments/quick.yaml. Throws config::ConfigError with file, line, key and value.
ExperimentConfig load_experiment(const std::string& file,
                                 const std::vector<std::string>& overrides = {});

/// The spec of the task run.task names (its observation, λ, action and info), without building
/// its environments: what `hyperrl info` sizes a fresh policy by.
env::EnvSpec task_spec(const ExperimentConfig& cfg);

/// The training env (ppo.n_envs rows on run.train_set()) and, when ppo.eval_every > 0, the
/// validation env (eval.episodes rows on eval.validation_set(); flight: mode "eval", sharing the
/// training env's solved trims). As rank r of a `world` of several: the rank's share of the rows
/// (rl::row_share) on the matching shard of the training stream, and the validation env on rank 0
/// only.
rl::TrainEnvs make_train_envs(const ExperimentConfig& cfg, const rl::World* world = nullptr);

/// A new run of `cfg` on the environments it names (as opts.world's rank, when given);
/// config.yaml and the checkpoints hold config::to_yaml(cfg).
std::unique_ptr<rl::Trainer> make_trainer(const ExperimentConfig& cfg,
                                          rl::TrainerOptions opts = {});

/// The experiment of the run in `run_dir`: the config its checkpoint.pt stores, with `overrides`
/// ("ppo.total_timesteps=2e6") applied. Throws hyperrl::CheckpointError when there is none.
ExperimentConfig run_experiment(const std::string& run_dir,
                                const std::vector<std::string>& overrides = {});

/// Continues the run in `run_dir` as `cfg` (its run_experiment): a Trainer writing there, loaded
/// from its checkpoint.pt.
std::unique_ptr<rl::Trainer> resume_trainer(const std::string& run_dir, const ExperimentConfig& cfg,
                                            rl::TrainerOptions opts = {});

}  // namespace hyperrl::tasks
