// The PPO training loop in CleanRL's shape (collect, GAE, update, log) with SB3's semantics, on any
// VecEnv, with its run directory (resolved config, progress.csv, checkpoints, weights) and exact
// resume (docs/model.md §9 Policies and PPO). It reads the learner's sections of the config only;
// the task side builds the environments and hands over the resolved YAML of the whole experiment.
// The header is torch-free: the model is only forward-declared.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "hyperrl/env/vec_env.h"
#include "hyperrl/rl/learner_config.h"
#include "hyperrl/rl/run_dir.h"

namespace hyperrl::nn {
class ActorCriticImpl;
}

namespace hyperrl::rl {

class World;

/// How a Trainer reports and where it writes.
struct TrainerOptions {
  std::string run_dir;    // run directory; "" writes nothing (tests, benchmarks)
  ProgressStyle console;  // the console report (run_dir.h); quiet by default
  // The data-parallel world this Trainer is one rank of (null: a single process). Every rank gets
  // the same config and run_dir; rank 0 alone writes the run directory and validates. The train
  // env holds this rank's share of ppo.n_envs rows (rl::row_share) on run.train_set().shard(...).
  std::shared_ptr<World> world;
};

/// The environments of a run, built from its config by the caller (the CLI's registry): `train`
/// with ppo.n_envs rows on run.train_set(); `validation` (null: no validation) flies
/// eval.validation_set() every ppo.eval_every iterations, one episode per row.
struct TrainEnvs {
  std::unique_ptr<env::VecEnv> train;
  std::unique_ptr<env::VecEnv> validation;
};

/// Sets torch intra-op threads (run.torch_threads) and one inter-op thread, once per process, and
/// logs both with the worker count; also raises glibc's mmap/trim thresholds so large tensor
/// buffers are reused instead of re-mapped. Call before any torch work.
void configure_threads(const RunConfig& run);

/// The config YAML stored in the checkpoint file `path` (the run's `config_yaml`). Throws
/// hyperrl::CheckpointError on a file that is not a checkpoint.
std::string checkpoint_config_yaml(const std::string& path);
/// The policy weights stored in the checkpoint file `path` (nn::load_policy_bytes reads them).
/// Throws hyperrl::CheckpointError on a file that is not a checkpoint.
std::vector<char> checkpoint_policy_weights(const std::string& path);
/// Whether `path` reads as a hyperrl checkpoint (false for weights, TorchScript and other files).
bool is_checkpoint_file(const std::string& path);

class Trainer {
 public:
  /// A new run of `cfg` on `envs`. `config_yaml` is the resolved config of the whole experiment:
  /// written verbatim to config.yaml and into every checkpoint. Seeds torch's generator (network
  /// init) with run.seed; sampling and shuffling use hyperrl::Rng streams of run.seed. To resume,
  /// build the Trainer from the stored config (checkpoint_config_yaml), then load_checkpoint.
  Trainer(LearnerConfig cfg, std::string config_yaml, TrainEnvs envs, TrainerOptions opts = {});
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// True once total_timesteps env steps have been collected.
  bool finished() const;
  /// One iteration: collect n_steps × n_envs, GAE, update, log; evaluates and checkpoints on
  /// schedule.
  IterationLog iterate();
  /// Iterates until finished(), `max_iterations` more iterations (< 0: no limit) or `should_stop`
  /// returns true (checked between iterations), then writes the final checkpoint.pt and
  /// policy.weights (nn::save_weights format) into the run directory.
  void train(int64_t max_iterations = -1, const std::function<bool()>& should_stop = {});

  /// The complete training state (weights, optimiser, every RNG, counters, env state, config).
  /// In a world: collective (every rank calls it); rank 0 gets the world's checkpoint, the other
  /// ranks an empty string.
  std::string checkpoint_bytes() const;
  /// Every rank of a world loads the same bytes (its own share of them); the parameters are then
  /// broadcast from rank 0.
  void load_checkpoint_bytes(const std::string& bytes, const std::string& what = "<bytes>");
  /// Atomic save to a file (rank 0 writes; collective in a world), and the load of one.
  void save_checkpoint(const std::string& path) const;
  void load_checkpoint(const std::string& path);

  std::shared_ptr<nn::ActorCriticImpl> model() const;
  const LearnerConfig& config() const;
  int64_t num_timesteps() const;
  int64_t iteration() const;
  /// The threads the update runs on (PpoLearner::threads).
  int learner_threads() const;
  /// The spec of the task it trains on (the training env's).
  const env::EnvSpec& env_spec() const;
  const std::string& run_dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hyperrl::rl
