// What a command will allocate, estimated before anything is (docs/hardening.md, "Resource
// bounds"): the networks with their gradients and Adam moments, the rollout buffer, the update's
// working set and the environment rows of a training run; the kept episode records and the rows of
// an evaluation. Refused above a limit: HYPERRL_MEMORY_LIMIT_GB, else this machine's physical
// memory. Plain C++.
#pragma once

#include <cstdint>
#include <string>

#include "hyperrl/tasks/experiment.h"

namespace hyperrl::cli {

/// Bytes by part; total() is their sum.
struct MemoryEstimate {
  double network = 0;   // parameters, gradients, Adam moments and the rollout's snapshot
  double rollout = 0;   // the n_envs × n_steps buffer (observations, λ, actions, scalars)
  double update = 0;    // one minibatch's activations and their gradients
  double envs = 0;      // environment rows (training and validation)
  double episodes = 0;  // kept episode records (evaluation)
  double total() const { return network + rollout + update + envs + episodes; }
  /// "about 312 MB (network 2.1 MB, rollout 120 MB, update 40 MB, environments 150 MB)".
  std::string describe() const;
};

/// A training run of `cfg` on one rank of a world of `world_size` (its share of ppo.n_envs).
MemoryEstimate training_memory(const tasks::ExperimentConfig& cfg, int world_size = 1);

/// `hyperrl eval` of `policies` policies on `protocols` sets of `episodes` episodes each, `rows` at
/// a time (flight task).
MemoryEstimate eval_memory(int64_t policies, int64_t protocols, int64_t episodes, int64_t rows);

/// The limit in bytes and where it comes from ("HYPERRL_MEMORY_LIMIT_GB=8", "this machine's
/// physical memory"). Throws hyperrl::Error on a malformed HYPERRL_MEMORY_LIMIT_GB.
double memory_limit(std::string* source = nullptr);

/// Throws hyperrl::Error (exit 2) naming `what`, the estimate and the limit when the estimate is
/// above the limit.
void require_memory(const MemoryEstimate& e, const std::string& what);

}  // namespace hyperrl::cli
