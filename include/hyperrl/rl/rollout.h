// Rollout storage and collection (SB3's OnPolicyAlgorithm.collect_rollouts): T steps of N rows
// stored in float32 tensors allocated once, one batched policy forward per step, a Gaussian sample
// per row from the row's own stream, the batched value pass and the time-limit bootstrap.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/vec_env.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fast_actor.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/run_dir.h"

namespace hyperrl::nn {
class FusedActorCritic;
}

namespace hyperrl::rl {

/// One rollout of T steps × N rows of an env's dims. obs/lam hold T + 1 steps: row t is the input
/// of step t (row T starts the next rollout); lam is undefined when the task has no λ.
struct RolloutBuffer {
  RolloutBuffer(int64_t steps, const env::VecEnv& env);

  int64_t T, N, od, ld, ad;
  torch::Tensor obs, lam, actions, rewards, log_prob, values, advantages, returns, last_values;
  std::vector<uint8_t> terminated, truncated, dones;  // [T, N]
  std::vector<float> final_obs, final_lam;            // [N, ·] scratch for ended rows
  std::vector<int64_t> boot_idx;                      // flat (t, i) of truncated steps
  std::vector<float> boot_obs, boot_lam;              // their final observations

  float* obs_at(int64_t t) { return obs.data_ptr<float>() + t * N * od; }
  float* lam_at(int64_t t) { return ld > 0 ? lam.data_ptr<float>() + t * N * ld : nullptr; }
  /// The T·N samples of the rollout, flattened for the update; with `next_steps`, also each
  /// sample's next observation and episode mask (CAPS' temporal term; otherwise left undefined, so
  /// the minibatches copy nothing more).
  RolloutTensors samples(bool next_steps = false);
  /// The last observation starts the next rollout.
  void carry_last();
};

/// The deterministic actor forward of `rows` rows, on a thread pool: one FastActor per worker
/// (refreshed from the model by sync()) or the torch model.
class ActorForward {
 public:
  ActorForward(std::shared_ptr<nn::ActorCriticImpl> model, ThreadPool& pool);
  /// Copies the model's current actor weights into every worker's FastActor.
  void sync();
  void means(const float* obs, const float* lam, int64_t rows, float* mean, bool fast);
  ThreadPool& pool() { return pool_; }

 private:
  std::shared_ptr<nn::ActorCriticImpl> model_;
  ThreadPool& pool_;
  std::vector<nn::FastActor> fast_;  // one per worker
};

/// Training episodes as the logs see them: the last `kWindow` (SB3's stats_window_size) and the
/// count of all.
struct EpisodeWindow {
  static constexpr std::size_t kWindow = 100;
  std::deque<env::EpisodeInfo> last;
  int64_t total = 0;

  void add(env::EpisodeInfo e);
  /// The rollout/ columns of `l`: means over `last` (NaN when empty; a metric the task reports as
  /// NaN, such as MPE without a path, stays NaN).
  void fill(IterationLog* l) const;
};

/// Seconds spent stepping the env and in the per-step policy forward and sampling.
struct CollectTimes {
  double env_s = 0, inference_s = 0;
};

/// An episode that ended during a rollout, with the rollout step it ended on.
struct EndedEpisode {
  int64_t step = 0;
  env::EpisodeInfo info;
};

/// Collects one rollout of buf.T steps from buf.obs[0] ("fast" or torch forward), sampling row i's
/// actions from row_rng[i]; the episodes that end are appended to `ended` in the order they end.
CollectTimes collect_rollout(env::VecEnv& env, nn::ActorCriticImpl& model, ActorForward& actor,
                             bool fast, std::vector<Rng>& row_rng, RolloutBuffer& buf,
                             std::vector<EndedEpisode>& ended);

/// The batched pass over the rollout: old log-probs and values, the last values, and the
/// time-limit bootstrap folded into the rewards (SB3: r += γ V(final_obs), float32). The old
/// log-probs and values come from `fused` when given (the forward the fused update runs, so the
/// first minibatch's ratio is 1 up to float rounding), else from the torch modules. Returns s.
double evaluate_rollout(nn::ActorCriticImpl& model, double gamma, RolloutBuffer& buf,
                        nn::FusedActorCritic* fused = nullptr);

}  // namespace hyperrl::rl
