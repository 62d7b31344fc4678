// The actor-critic policies of the paper (§III-A, §IV-A): MLP, FiLM and LoRA(n_r) hypernetwork
// actors with plain or hyper-conditioned (+HC) critics, a diagonal Gaussian with a
// state-independent log-std, SB3's initialisation, and weight files (docs/model.md §9 Policies and
// PPO). Layers live in nn/layers.h.
#pragma once

#include <torch/nn/module.h>
#include <torch/types.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hyperrl/nn/model_config.h"
#include "hyperrl/nn/snapshot.h"

namespace hyperrl::nn {

/// What PPO needs for a minibatch, one row per sample.
struct Evaluation {
  torch::Tensor log_prob;  // [B] log π(a | o, λ), summed over action dims
  torch::Tensor entropy;   // [B] entropy of π(· | o, λ), summed over action dims
  torch::Tensor value;     // [B] V(o, λ)
  torch::Tensor mean;      // [B, act] the Gaussian's mean
};

/// Log-density of a diagonal Gaussian, summed over the last dim: mean [B, act], log_std [act],
/// actions [B, act] -> [B].
torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& actions);
/// Entropy of the diagonal Gaussian, summed over dims: log_std [act] -> scalar.
torch::Tensor gaussian_entropy(const torch::Tensor& log_std);

/// Distinct rows of lam [B, k] (float32, CPU, k <= 16) in ascending lexicographic order (the order
/// of torch::unique_dim, which the exported TorchScript uses): `first` [D] the first row of each,
/// `inverse` [B] each row's index among them. O(B) with a small hash table. Returns false (no
/// result) above kMaxDistinctLambda distinct rows or for other inputs. The hypernetworks run once
/// per distinct row with it.
bool distinct_lambda_rows(const torch::Tensor& lam, torch::Tensor& first, torch::Tensor& inverse);

/// Base of every policy. obs [B, dims.obs], lam [B, dims.lam] (lam may be undefined when dims.lam =
/// 0).
class ActorCriticImpl : public torch::nn::Module {
 public:
  ActorCriticImpl(ModelConfig cfg, Dims dims);

  /// Deterministic action (the Gaussian mean), [B, act].
  virtual torch::Tensor action_mean(const torch::Tensor& obs, const torch::Tensor& lam) = 0;
  /// State value, [B].
  virtual torch::Tensor value(const torch::Tensor& obs, const torch::Tensor& lam) = 0;
  /// Both, sharing the hypernetwork pass: {[B, act], [B]}.
  virtual std::pair<torch::Tensor, torch::Tensor> mean_and_value(const torch::Tensor& obs,
                                                                 const torch::Tensor& lam);
  /// log-prob, entropy and value of `actions` [B, act] (diagonal Gaussian, summed over act dims).
  Evaluation evaluate(const torch::Tensor& obs, const torch::Tensor& lam,
                      const torch::Tensor& actions);

  /// A plain copy of the actor's current (effective) weights for FastActor, analysis and export.
  virtual ActorSnapshot actor_snapshot() = 0;

  /// Trainable parameters of this module, and the SB3-equivalent count.
  ParamCount parameter_count() const;
  const ModelConfig& config() const { return cfg_; }
  const Dims& dims() const { return dims_; }
  std::string architecture() const { return architecture_name(cfg_); }

  torch::Tensor log_std;  // [act], parameter, init cfg.log_std_init

 protected:
  ModelConfig cfg_;
  Dims dims_;
};

/// Builds and initialises (SB3: orthogonal √2 hidden and hypernetwork, 0.01 action head, 1 value
/// head, zero biases) the policy a config selects, using torch's global generator. Throws
/// hyperrl::Error on an invalid config (see validate()).
std::shared_ptr<ActorCriticImpl> make_actor_critic(const ModelConfig& cfg, const Dims& dims);

/// Weight files: a pickled dict {format, architecture, model_yaml, dims, tensors: {name: tensor}}
/// holding every named parameter and buffer. Python reads it with torch.load(path).
/// Save writes atomically (hyperrl::write_file_atomic: temporary file, fsync, rename). Throws
/// hyperrl::CheckpointError on I/O failure.
void save_weights(ActorCriticImpl& model, const std::string& path);
/// The same as bytes (for embedding in a checkpoint).
std::vector<char> serialize_weights(ActorCriticImpl& model);

/// Copies the weights from a file into `model`. A missing, truncated or corrupt file, an
/// architecture or dims mismatch, a missing tensor or a shape mismatch throws
/// hyperrl::CheckpointError.
void load_weights(ActorCriticImpl& model, const std::string& path);
void deserialize_weights(ActorCriticImpl& model, const std::vector<char>& bytes,
                         const std::string& what = "<bytes>");

/// A policy rebuilt from a weights file alone (its config and dims are stored in it).
struct LoadedPolicy {
  ModelConfig config;                      // the model: section it was built from
  Dims dims;                               // its sizes
  std::shared_ptr<ActorCriticImpl> model;  // weights loaded, eval mode
};
LoadedPolicy load_policy(const std::string& path);
LoadedPolicy load_policy_bytes(const std::vector<char>& bytes, const std::string& what = "<bytes>");

/// Resolves RUN_OR_CHECKPOINT to a weights file (save_weights format): a file is taken as is; a
/// directory is searched for policy.weights, then the last (by name) checkpoints/*/policy.weights.
/// Throws hyperrl::CheckpointError when nothing is found.
std::string find_policy_weights(const std::string& run_or_checkpoint);

}  // namespace hyperrl::nn
