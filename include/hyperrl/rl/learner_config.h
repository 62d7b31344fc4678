// The learner's sections of an experiment file (run:, model:, ppo:, eval:): what the Trainer reads.
// The task's sections and the whole file are the task side's (src/cli/experiment.h). Plain C++
// (no torch).
#pragma once

#include <string>

#include "hyperrl/config/config.h"
#include "hyperrl/core/label.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/nn/model_config.h"
#include "hyperrl/rl/ppo_config.h"

namespace hyperrl::rl {

/// `run:` section: identity, seeding and threads of one training run.
struct RunConfig {
  std::string name = "quick";    // run name; the run directory is out_dir/name
  std::string out_dir = "runs";  // parent folder of run directories
  int64_t seed = 1;              // run seed: env episodes, network init and sampling derive from it
  int threads = 2;               // environment worker threads (1..64)
  int torch_threads = 2;         // the PPO update's threads (1..64; the same result for any count)
  std::string task = "flight";   // the task registry builds its envs: flight (CZ-150) | pendulum

  void visit(config::Visitor& v) {
    v.field("name", name, config::non_empty());
    if (v.reading() &&
        (name == "." || name == ".." || name.find_first_of("/\\") != std::string::npos))
      v.fail("name",
             "must be one folder name inside out_dir (no '/', '.' or '..'), got '" + name + "'");
    if (const std::string why = v.reading() ? label_problem(name) : ""; !why.empty())
      v.fail("name", why +
                         ": a run's name is written into CSV and Markdown tables, so it may not "
                         "hold a comma, a double quote, '|' or a control character");
    v.field("out_dir", out_dir, config::non_empty());
    v.field("seed", seed, config::non_negative());
    v.field("threads", threads, config::range(1, 64));
    v.field("torch_threads", torch_threads, config::range(1, 64));
    v.field("task", task, config::one_of({"flight", "pendulum"}));
  }
  /// The training stream: unbounded episodes of the mixture, keyed by the run seed.
  env::EpisodeSet train_set() const {
    return env::EpisodeSet{env::Protocol::kTrain, static_cast<uint64_t>(seed), 0, -1};
  }
};

/// `eval:` section: the periodic evaluation during training (every ppo.eval_every iterations), on a
/// fixed episode set run deterministically (the Gaussian mean), keeping the best model.
/// The validation set is keyed by eval.seed (independent of run.seed), so every evaluation of every
/// run sees the same episodes; flight runs the static-failure protocol without the 25 m stop. The
/// experiment rejects eval.seed == env.eval_seed: the best model is chosen on episodes that are not
/// part of the sets `hyperrl eval` reports.
struct TrainEvalConfig {
  int episodes = 30;       // episodes in the fixed set (one per row, run in parallel), >= 1
  int64_t seed = 1000003;  // seed of the validation set, != env.eval_seed

  void visit(config::Visitor& v) {
    v.field("episodes", episodes, config::range(1, 100000));
    v.field("seed", seed, config::non_negative());
  }
  /// The validation set: episodes [0, episodes) of the static protocol under eval.seed.
  env::EpisodeSet validation_set() const {
    return env::EpisodeSet{env::Protocol::kStatic, static_cast<uint64_t>(seed), 0, episodes};
  }
};

/// The learner's sections; an experiment file adds the task's (and orders all of them).
struct LearnerConfig {
  RunConfig run;
  nn::ModelConfig model;
  PpoConfig ppo;
  TrainEvalConfig eval;
};

}  // namespace hyperrl::rl
