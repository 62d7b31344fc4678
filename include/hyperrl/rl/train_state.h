// The state of a training run and its checkpoint bytes: everything needed to continue bit-exactly
// (weights, optimiser, env state, every random stream, counters, the next rollout's first
// observation and the full record of the recent episodes), with the run's config.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/vec_env.h"
#include "hyperrl/rl/rollout.h"

namespace hyperrl::rl {

class PpoLearner;

/// What the loop itself carries from iteration to iteration.
struct TrainState {
  int64_t num_timesteps = 0;                                    // env steps collected, all rows
  int64_t iteration = 0;                                        // iterations done
  double best_eval = std::numeric_limits<double>::quiet_NaN();  // best mean validation score
  EpisodeWindow episodes;                                       // training episodes
  std::vector<Rng> row_rng;                                     // [N] action-noise streams
  Rng shuffle_rng;                                              // minibatch permutations
};

/// The parts of a run a checkpoint holds besides the TrainState.
struct RunParts {
  nn::ActorCriticImpl& model;
  PpoLearner& learner;
  env::VecEnv& env;
  RolloutBuffer& rollout;  // its obs[0] / lam[0] start the next rollout
};

/// What one rank of a world holds of its own rows: its env's state, its rows' sampling streams
/// and the next rollout's first observation (and λ) of its rows. Bytes, to travel between ranks.
std::string rank_state(const TrainState& s, const RunParts& run);

/// The checkpoint of a run (a torch archive; `config_yaml` is stored for resume and read back by
/// checkpoint_config_yaml, declared in trainer.h). `ranks` holds every rank's rank_state in rank
/// order (one entry: a single process, the same entries as before worlds existed); the row-wise
/// parts are stored as the world's rows, the env states one entry per rank.
std::string checkpoint_bytes(const std::string& config_yaml, const TrainState& s,
                             const RunParts& run, const std::vector<std::string>& ranks);
/// Restores a run from checkpoint bytes: rank `rank` of a world of `world_size` takes its env
/// state and its rows [rows.base, rows.base + rows.rows). Throws hyperrl::CheckpointError, naming
/// `what`, on bytes that are not a checkpoint of this format or do not fit the run (world size,
/// row count, shapes).
void load_checkpoint(const std::string& bytes, const std::string& what, TrainState* s,
                     const RunParts& run, int rank = 0, int world_size = 1);

/// The episode records as bytes and back (every field, `cause` and the labels included).
std::string encode_episodes(const std::deque<env::EpisodeInfo>& episodes);
std::deque<env::EpisodeInfo> decode_episodes(const std::string& bytes, const std::string& what);

}  // namespace hyperrl::rl
