// The one deterministic episode loop: step buffers for N rows of an env's dims, and a runner that
// flies a bounded EpisodeSet with a policy callback (evaluation, validation during training,
// `hyperrl fly` and `simulate`). Plain C++.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "hyperrl/env/episode_set.h"
#include "hyperrl/env/vec_env.h"

namespace hyperrl::env {

/// Where reset/step write for every row of an env, plus the actions the policy writes: row-major
/// [rows, dim] vectors sized once; lam and final_lam stay empty (null in outputs()) without a λ.
struct StepBuffers {
  StepBuffers(int rows, int obs_dim, int lam_dim, int act_dim);
  explicit StepBuffers(const VecEnv& env);

  /// The StepOutputs pointing at these buffers.
  StepOutputs outputs();
  float* lam_or_null() { return lam.empty() ? nullptr : lam.data(); }

  int rows, obs_dim, lam_dim, act_dim;
  std::vector<float> obs, lam, act, reward;
  std::vector<uint8_t> terminated, truncated;
  std::vector<float> final_obs, final_lam;
};

/// A deterministic policy: actions [n, act_dim] for obs [n, obs_dim] and lam [n, lam_dim] (null
/// when the task has no failure vector). A row's action must not depend on n or other rows.
using PolicyFn = std::function<void(const float* obs, const float* lam, int n, float* actions)>;
/// Called after reset() (step 0, nothing ended) and after every step t = 1, 2, ... with the
/// episodes that ended in it, in the order the env reported them (row order within a step).
using StepObserver = std::function<void(int64_t step, const std::vector<EpisodeInfo>& ended)>;

/// Called before the policy acts with the rows that start an episode in this step (all rows at the
/// first step; then the rows whose episode ended in the step before): where a stateful controller
/// resets its rows.
using StartFn = std::function<void(const uint8_t* first, int n)>;

/// Flies the bounded set `set` on `env` (set_episodes, reset, then steps until all_done()) with
/// `policy`. Returns every finished episode, ordered by episode index; throws hyperrl::Error when
/// the set is unbounded or not every episode finished.
std::vector<EpisodeInfo> run_episodes(VecEnv& env, const EpisodeSet& set, const PolicyFn& policy,
                                      const StepObserver& observe = {}, const StartFn& start = {});

}  // namespace hyperrl::env
