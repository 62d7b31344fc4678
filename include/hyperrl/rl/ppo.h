// The PPO update of Stable-Baselines3 (ppo/ppo.py, PPO.train, SB3 2.x): clipped surrogate, value
// MSE with optional value clipping, entropy term, per-minibatch advantage normalisation, Adam (eps
// 1e-5), global gradient-norm clipping (torch.nn.utils.clip_grad_norm_) and the per-minibatch
// target-KL stop taken before the optimiser step. docs/model.md §9.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/ppo_config.h"
#include "hyperrl/rl/world.h"

namespace hyperrl::nn {
class FusedActorCritic;
}

namespace hyperrl::rl {

/// Flattened rollout samples, one row per (step, env): S = n_steps * n_envs.
struct RolloutTensors {
  torch::Tensor obs;           // [S, obs] float32
  torch::Tensor lam;           // [S, lam] float32, undefined when the task has no failure vector
  torch::Tensor actions;       // [S, act] Gaussian samples, unclipped
  torch::Tensor old_log_prob;  // [S] log π_old(a | o, λ)
  torch::Tensor old_values;    // [S] V_old(o, λ)
  torch::Tensor advantages;    // [S] GAE advantages (not normalised)
  torch::Tensor returns;       // [S] advantages + old_values (the value target)
  // the step after each sample in its row (CAPS' temporal term): obs/lam of step t + 1, and 1
  // where that step belongs to the same episode (0 after an episode's last step); undefined when
  // the data has none
  torch::Tensor next_obs, next_lam, next_valid;

  int64_t size() const { return obs.size(0); }
  /// The rows `idx` [M] (int64) of every tensor.
  RolloutTensors index(const torch::Tensor& idx) const;
};

/// Coefficients of the PPO objective.
struct LossOptions {
  double clip_range = 0.2;          // surrogate clip ε
  double clip_range_vf = 0.0;       // value clip; 0 = off
  double ent_coef = 0.0;            // entropy coefficient
  double vf_coef = 0.5;             // value-loss coefficient
  double bound_coef = 0.0;          // bounds loss on the action mean beyond ±1 (PpoConfig)
  bool normalize_advantage = true;  // per-minibatch (A − mean) / (std + 1e-8), only when M > 1
};

/// The loss of one minibatch and its logged terms (scalars; loss carries the graph).
struct LossTerms {
  torch::Tensor loss;           // policy_loss + ent_coef · entropy_loss + vf_coef · value_loss
  torch::Tensor policy_loss;    // −mean(min(A ρ, A clip(ρ, 1 ± ε)))
  torch::Tensor value_loss;     // mse(returns, V_pred), V_pred optionally clipped around old values
  torch::Tensor entropy_loss;   // −mean(entropy)
  torch::Tensor approx_kl;      // mean((ρ − 1) − log ρ), no graph
  torch::Tensor clip_fraction;  // mean(|ρ − 1| > ε), no graph
};

/// The statistics a minibatch's advantages are normalised with in a world: the mean and unbiased
/// standard deviation of the whole minibatch over every rank. (One process uses the minibatch's
/// own, as SB3.)
struct AdvantageStats {
  bool own = true;  // the minibatch's own statistics; else mean and std below
  double mean = 0.0, std = 0.0;
};

/// SB3's PPO objective for minibatch `mb` given the current policy's evaluation of it: every term
/// a mean over mb's samples. With `world`, the advantages are normalised with the world's
/// statistics instead of mb's own.
LossTerms ppo_loss(const nn::Evaluation& ev, const RolloutTensors& mb, const LossOptions& opt,
                   const AdvantageStats* world = nullptr);

/// The bounds loss of each sample's action mean [B, act] -> [B]:
/// Σ_j max(0, μ_j − 1)² + max(0, −1 − μ_j)² (PpoConfig::bound_coef).
torch::Tensor bound_loss(const torch::Tensor& mean);

/// CAPS' distance per sample, ‖mean − target‖₂ over the action dims ([B, act] x2 -> [B]), with
/// 1e-12 inside the root so its gradient is defined at 0.
torch::Tensor caps_distance(const torch::Tensor& mean, const torch::Tensor& target);

/// torch.nn.utils.clip_grad_norm_ (torch 1.13, L2): total = ‖(‖g_i‖)_i‖, every g_i *= min(1,
/// max_norm / (total + 1e-6)). Parameters without a gradient are skipped. Returns the total norm.
double clip_grad_norm(const std::vector<torch::Tensor>& params, double max_norm);

/// SB3's schedules: constant lr, or linear lr · progress_remaining (1 at the start, 0 at the end).
double learning_rate(const PpoConfig& cfg, double progress_remaining);

/// Statistics of one update (SB3's train/* keys).
struct UpdateStats {
  double policy_gradient_loss = 0.0;  // mean over all minibatches of all epochs
  double value_loss = 0.0;            // same
  double entropy_loss = 0.0;          // same
  double clip_fraction = 0.0;         // same
  double approx_kl = 0.0;             // mean over the minibatches of the last epoch run (SB3)
  double loss = 0.0;                  // the last minibatch's loss
  double std = 0.0;                   // mean of exp(log_std) after the update
  double learning_rate = 0.0;         // lr used
  int64_t n_updates = 0;              // epochs run so far in the whole run (SB3's _n_updates)
  int epochs = 0;                     // epochs run in this update
  int64_t minibatch_steps = 0;        // optimiser steps taken in this update
  bool early_stopped = false;         // the target-KL stop fired
  double seconds = 0.0;               // wall time of the update
  double world_seconds = 0.0;         // ... of it in the world's collectives (0 for one process)
};

/// Returns a permutation of [0, n) for one epoch.
using Permutation = std::function<std::vector<int64_t>(int64_t n)>;

/// Fisher–Yates shuffle of [0, n) drawing n − 1 numbers from `rng` (checkpointable, unlike torch's
/// global generator).
std::vector<int64_t> random_permutation(int64_t n, Rng& rng);

/// PPO's learner: owns the Adam optimiser over all of the model's parameters.
///
/// In a world of several ranks (`world`, with this rank's `share` of the env rows), `data` holds
/// this rank's rows of the world's rollout (t-major, share.rows per step). Every rank draws the
/// same permutation of the world's T · share.total samples and takes its own samples of each
/// minibatch; the minibatch's advantage mean and standard deviation are the world's (one
/// all-reduce of sums per epoch), each rank's loss is its samples' share of the world's mean loss
/// (the same loss as one process's, times the share), the gradients are summed over ranks (one
/// all-reduce per minibatch) before the clip and the Adam step, the KL stop reads the world's KL,
/// and the logged terms are summed once at the end: the same update as one process over the whole
/// rollout, up to float summation order. One process is a world of one (no world given), whose
/// collectives are skipped.
///
/// `threads` (run.torch_threads) is the update's thread count: with two or more, the fused pass
/// runs the actor and the critic in parallel and the Adam step splits its entries (fused.h); the
/// result is bit for bit the one-thread result.
class PpoLearner {
 public:
  PpoLearner(std::shared_ptr<nn::ActorCriticImpl> model, const PpoConfig& cfg,
             std::shared_ptr<World> world = nullptr, RowShare share = {}, int threads = 1);
  ~PpoLearner();

  /// n_epochs passes over `data` in minibatches of batch_size taken in the order `permute` gives
  /// (the last minibatch of an epoch may be smaller, as in SB3). `progress_remaining` sets the lr.
  UpdateStats update(const RolloutTensors& data, double progress_remaining,
                     const Permutation& permute);

  /// Whether the minibatch steps run the fused pass (nn/fused.h) instead of autograd.
  bool fused() const;
  /// That pass (null with autograd), for the rollout's batched evaluation.
  nn::FusedActorCritic* fused_pass() const;
  /// The threads the update runs on (1 with autograd or without a BLAS two threads may share).
  int threads() const;

  /// Sets the learning rate of every parameter group.
  void set_learning_rate(double lr);

  /// Optimiser state as bytes (torch archive) and back.
  std::string save_optimizer() const;
  void load_optimizer(const std::string& bytes);

  int64_t n_updates() const { return n_updates_; }
  void set_n_updates(int64_t n) { n_updates_ = n; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int64_t n_updates_ = 0;
};

}  // namespace hyperrl::rl
