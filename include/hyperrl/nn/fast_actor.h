// A hand-written forward of an actor snapshot (plain C++, no torch, no allocation per call) for
// rollout inference and deployment latency: batch-1 or batched deterministic action means.
// Equations: snapshot.h (paper §III-A). Compiled with the project's SIMD flags (-O3, -march=native
// when HYPERRL_NATIVE) in its own translation unit; nothing CPU-specific leaks through this header.
#pragma once

#include <memory>

#include "hyperrl/nn/snapshot.h"

namespace hyperrl::nn {

/// Computes mean = actor(obs, lam) for row-major float buffers obs [B, obs], lam [B, lam] into
/// out [B, act]. A row's result does not depend on B or on the other rows.
///
/// The hypernetwork conditioning of each distinct λ row is computed once and cached (λ takes a few
/// values per batch); the cache is cleared by set_weights. Not thread-safe: give every worker
/// thread its own copy (copies share the weights, each has its own scratch and cache).
class FastActor {
 public:
  FastActor();
  explicit FastActor(const ActorSnapshot& snapshot);
  FastActor(const FastActor& other);
  FastActor& operator=(const FastActor& other);
  FastActor(FastActor&&) noexcept;
  FastActor& operator=(FastActor&&) noexcept;
  ~FastActor();

  /// Replaces the weights by a new snapshot (the shape may change).
  void set_weights(const ActorSnapshot& snapshot);
  /// Batched deterministic forward. lam may be null when dims.lam == 0.
  void forward(const float* obs, const float* lam, int batch, float* out);

  const Dims& dims() const;
  bool empty() const { return impl_ == nullptr; }

 private:
  struct Weights;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hyperrl::nn
