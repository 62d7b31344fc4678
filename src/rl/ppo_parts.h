// Internal to src/rl: the fused update's PPO loss, written out with its gradients (the hand-derived
// twin of ppo_loss, tested against it), and CAPS' smoothness terms (docs/model.md §9).
#pragma once

#include <torch/torch.h>

#include <utility>

#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/ppo.h"

namespace hyperrl::rl {

/// A minibatch's loss as sums over its samples (one process's or one rank's).
struct LossSums {
  double pg = 0, vl = 0, el = 0;  // Σ −min(A ρ, A clip(ρ)), Σ (R − V_pred)², Σ −entropy
  double bl = 0;                  // Σ of the bounds loss (bound_loss) over the samples
  double kl = 0, clipped = 0;     // Σ (ρ − 1) − log ρ, #{|ρ − 1| > ε}
};

/// ppo_loss's terms from the fused forward's mean and value for the minibatch `mb`, as sums, and
/// the gradients of (Σ pg + ent_coef Σ el + vf_coef Σ vl + bound_coef Σ bl) / divisor with
/// respect to the mean [B, act], the value [B] and log_std [act] (the same expressions as
/// autograd's: the surrogate's gradient goes through the smaller term, all of it on a tie; clamp
/// passes inside its closed range). Advantages are (A − adv_mean) / (adv_std + 1e-8) when
/// `normalize`. Float per sample as torch.
LossSums fused_loss(const torch::Tensor& mean, const torch::Tensor& value,
                    const torch::Tensor& log_std, const RolloutTensors& mb, const PpoConfig& c,
                    bool normalize, double adv_mean, double adv_std, double divisor,
                    torch::Tensor& g_mean, torch::Tensor& g_value, torch::Tensor& g_log_std);

/// Mean and unbiased standard deviation of x [n] in double (two passes).
std::pair<double, double> mean_std(const torch::Tensor& x);

/// CAPS' fixed neighbours of minibatch `mb` (undefined when a term is off): the means at the next
/// step and their weights valid / Σ valid, and the means at the perturbed observations.
struct CapsTargets {
  torch::Tensor next_mean, next_weight, pert_mean;
  bool any() const { return next_mean.defined() || pert_mean.defined(); }
};
CapsTargets caps_targets(nn::ActorCriticImpl& model, const RolloutTensors& mb, const PpoConfig& c);
/// d(caps_loss)/d mean [B, act]: each term's weight times (μ − target) / ‖μ − target‖ (the fused
/// pass's share; autograd differentiates caps_loss itself, and the tests compare the two).
torch::Tensor caps_gradient(const torch::Tensor& mean, const CapsTargets& t, const PpoConfig& c);
/// The CAPS term of the loss for action means `mean` [B, act] (differentiable in `mean` only).
torch::Tensor caps_loss(const torch::Tensor& mean, const CapsTargets& t, const PpoConfig& c);

}  // namespace hyperrl::rl
