// The PPO training loop in CleanRL's shape (collect, GAE, update, log) with SB3's semantics, the
// run directory (resolved config, progress.csv, checkpoints, weights) and exact resume. SPEC §5.
// The header is torch-free: the model is only forward-declared.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hyperrl/env/vec_env.h"
#include "hyperrl/rl/experiment.h"

namespace hyperrl::nn {
class ActorCriticImpl;
}

namespace hyperrl::rl {

/// How a Trainer reports and where it writes.
struct TrainerOptions {
  std::string run_dir;          // run directory; "" writes nothing (tests, benchmarks)
  bool progress_line = false;   // one updating terminal line (for a TTY)
  bool log_iterations = false;  // one plain log line per iteration (when not a TTY)
};

/// One iteration's numbers: a progress.csv row. NaN where there is nothing to report yet.
struct IterationLog {
  int64_t iteration = 0;          // iterations done (1 after the first)
  int64_t total_timesteps = 0;    // env steps so far, all envs
  double fps = 0.0;               // env steps per second of this run segment (SB3 time/fps)
  double time_elapsed = 0.0;      // s since this process started training
  double ep_rew_mean = 0.0;       // mean return of the last 100 finished episodes
  double ep_len_mean = 0.0;       // their mean length, steps
  double mpe_mean = 0.0;          // their mean path error, m
  double maxpe_mean = 0.0;        // mean of their max path error, m
  double termination_rate = 0.0;  // fraction of them that terminated (not time limit)
  double policy_gradient_loss = 0.0, value_loss = 0.0, entropy_loss = 0.0, approx_kl = 0.0,
         clip_fraction = 0.0, loss = 0.0, explained_variance = 0.0, std = 0.0, learning_rate = 0.0;
  int64_t n_updates = 0;   // epochs run so far
  double rollout_s = 0.0;  // env stepping (incl. episode bookkeeping), s
  double inference_s =
      0.0;             // per-step policy forward + sampling, and the batched value/log-prob pass, s
  double gae_s = 0.0;  // GAE + flattening, s
  double update_s = 0.0;          // PPO update, s
  double eval_maxpe_mean = 0.0;   // mean MaxPE on the fixed evaluation set (NaN if not evaluated)
  double eval_mpe_mean = 0.0;     // mean MPE there (NaN if not evaluated)
  double eval_return_mean = 0.0;  // mean return there (NaN if not evaluated)
};

/// Builds the VecEnv of run.task (flight or pendulum) with ppo.n_envs rows seeded by run.seed.
std::unique_ptr<env::VecEnv> make_env(const ExperimentConfig& cfg);

/// Sets torch intra-op threads (run.torch_threads) and one inter-op thread, once per process, and
/// logs both with the worker count; also raises glibc's mmap/trim thresholds so large tensor
/// buffers are reused instead of re-mapped. Call before any torch work.
void configure_threads(const RunConfig& run);

/// The config stored in a checkpoint, with `overrides` ("ppo.total_timesteps=2e6") applied.
ExperimentConfig checkpoint_config(const std::string& checkpoint_path,
                                   const std::vector<std::string>& overrides = {});

class Trainer {
 public:
  /// A new run on `env` (null: make_env(cfg)). Seeds torch's generator (network init) with
  /// run.seed; sampling and shuffling use hyperrl::Rng streams of run.seed.
  Trainer(ExperimentConfig cfg, std::unique_ptr<env::VecEnv> env = nullptr,
          TrainerOptions opts = {});
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// Continues the run in `run_dir` from run_dir/checkpoint.pt, with config overrides applied.
  static std::unique_ptr<Trainer> resume(const std::string& run_dir, TrainerOptions opts,
                                         const std::vector<std::string>& overrides = {});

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
  std::string checkpoint_bytes() const;
  void load_checkpoint_bytes(const std::string& bytes, const std::string& what = "<bytes>");
  /// Atomic save to a file.
  void save_checkpoint(const std::string& path) const;

  std::shared_ptr<nn::ActorCriticImpl> model() const;
  const ExperimentConfig& config() const;
  int64_t num_timesteps() const;
  int64_t iteration() const;
  const std::string& run_dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hyperrl::rl
