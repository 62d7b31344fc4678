// The fused pass of the PPO update: one hand-written forward and backward of an actor-critic (MLP,
// FiLM, LoRA, ±HC) over the parameters its torch::nn modules own, without autograd's graph. It
// computes the same quantities as ActorCriticImpl::mean_and_value and the gradients autograd would
// leave in the parameters' .grad (tested against autograd on every architecture), with GEMMs on
// preallocated buffers and the elementwise work in plain loops. The modules stay the definition of
// every network; `ppo.fused_update: false` runs autograd instead. docs/model.md §9.
#pragma once

#include <torch/types.h>

#include <memory>
#include <string>

#include "hyperrl/nn/actor_critic.h"

namespace hyperrl {
class ThreadPool;
}

namespace hyperrl::nn {

/// Why `model` cannot run the fused pass, or "" when it can (spectral normalisation is not fused).
std::string fused_unsupported_reason(const ActorCriticImpl& model);

class FusedActorCritic {
 public:
  /// Binds to the model's parameters (by name). Throws hyperrl::Error when unsupported. With a
  /// `pool` of two or more threads (kept by the caller) and a BLAS that two threads may call at
  /// once (core/blas.h), the actor's and the critic's passes run in parallel, bit for bit as on
  /// one thread; otherwise, or without a pool, on the calling thread.
  explicit FusedActorCritic(ActorCriticImpl& model, ThreadPool* pool = nullptr);
  ~FusedActorCritic();
  FusedActorCritic(const FusedActorCritic&) = delete;
  FusedActorCritic& operator=(const FusedActorCritic&) = delete;

  /// Deterministic mean [B, act] and value [B] of obs [B, obs] and lam [B, lam] (float32; lam
  /// undefined when the task has none), keeping what backward() needs. The inputs must stay alive
  /// and unchanged until backward(). The outputs are valid until the next forward().
  void forward(const torch::Tensor& obs, const torch::Tensor& lam);
  const torch::Tensor& mean() const;
  const torch::Tensor& value() const;

  /// The threads the pass runs on: 1, or the pool's size when the actor and the critic run in
  /// parallel.
  int threads() const;

  /// Given dL/dmean [B, act], dL/dvalue [B] and dL/dlog_std [act] of a scalar loss L of the last
  /// forward, writes dL/dθ into every parameter's .grad (overwriting it; allocated when
  /// undefined): what zero_grad() and L.backward() would leave there.
  void backward(const torch::Tensor& g_mean, const torch::Tensor& g_value,
                const torch::Tensor& g_log_std);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hyperrl::nn
