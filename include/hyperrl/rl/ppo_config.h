// The `ppo:` config section: PPO hyperparameters with Stable-Baselines3's meaning (SB3 PPO, 2.x;
// docs/model.md §9). The defaults are the shipped policies' settings: SB3's where the paper gives
// none; rollout size, minibatch, epochs, training length and the lr schedule are our choices
// (docs/assumptions.md, "PPO"). Plain C++, no torch.
#pragma once

#include <cstdint>
#include <string>

namespace hyperrl::config {
class Visitor;
}

namespace hyperrl::rl {

/// YAML section `ppo:`.
struct PpoConfig {
  int n_envs = 64;        // environments stepped together (rows of the VecEnv), >= 1
  int n_steps = 256;      // steps per env per rollout (10.24 s of flight); n_envs * n_steps samples
  int batch_size = 1024;  // minibatch size (samples), >= 2
  int n_epochs = 5;       // passes over the rollout per update
  double lr = 3e-4;       // Adam learning rate (initial value for lr_schedule linear)
  std::string lr_schedule = "linear";  // linear (lr * remaining fraction, SB3) | constant
  double adam_eps = 1e-5;              // Adam epsilon (SB3 PPO: 1e-5)
  double gamma = 0.99;                 // discount, (0, 1]
  double reward_scale = 1.0;   // the learner's rewards are multiplied by this (> 0; 1 = as SB3);
                               // keeps the value targets ~ r/(1 − γ) in range at long horizons
  double gae_lambda = 0.95;    // GAE λ, [0, 1]
  double clip_range = 0.2;     // surrogate clip ε, > 0
  double clip_range_vf = 0.0;  // value clip; 0 = off (SB3's None)
  double ent_coef = 0.0;       // entropy coefficient
  // bounds loss on the action mean (rl_games' bounds_loss): + bound_coef · mean over samples of
  // Σ_j max(0, μ_j − 1)² + max(0, −1 − μ_j)²; beyond ±1 the environment clips, so the surrogate
  // alone never pulls a saturated mean back (docs/assumptions.md, "PPO"). 0: off
  double bound_coef = 0.0;
  // CAPS (Mysore et al. 2021), a temporal and a spatial smoothness penalty on the action mean:
  // + caps_temporal · mean over samples whose next step is in the same episode of ‖μ(s_t) −
  // μ(s_{t+1})‖ + caps_spatial · mean of ‖μ(s) − μ(s + ε)‖, ε ~ N(0, caps_sigma² I) in normalised
  // observation units; the neighbour's mean is held fixed (no gradient through it), so the fused
  // pass adds to its dL/dμ only (docs/model.md §9). 0: off. One process only (not data-parallel).
  double caps_temporal = 0.0;
  double caps_spatial = 0.0;
  double caps_sigma = 0.05;
  double vf_coef = 0.5;             // value-loss coefficient
  double max_grad_norm = 0.5;       // global gradient-norm clip, > 0
  double target_kl = 0.0;           // early stop at approx_kl > 1.5 target_kl; 0 = off (SB3's None)
  bool normalize_advantage = true;  // per-minibatch (std + 1e-8), SB3
  int64_t total_timesteps = 10000000;  // env steps to train for (all envs together)
  int eval_every = 20;                 // iterations between evaluations on the fixed set; 0 = never
  int checkpoint_every = 20;  // iterations between checkpoints (and at the end); 0 = end only
  std::string rollout_inference = "fast";  // fast: plain-C++ snapshot forward; torch: torch forward
  bool fused_update = true;  // the update's forward + backward by the fused pass (nn/fused.h) where
                             // the architecture allows (not spectral norm); false: autograd

  void visit(config::Visitor& v);
  /// Samples per rollout (n_envs * n_steps).
  int64_t rollout_size() const { return static_cast<int64_t>(n_envs) * n_steps; }
};

}  // namespace hyperrl::rl
