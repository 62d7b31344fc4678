// A plain copy of an actor's weights (no torch): the common currency of the fast C++ forward
// (fast_actor.h), the Lipschitz analysis (analysis.h) and the export (export/torchscript.h).
// Equations: paper §III-A (main network, FiLM, LoRA); docs/model.md §9.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/nn/model_config.h"

namespace hyperrl::nn {

/// A row-major float matrix.
struct Matrix {
  int rows = 0;             // number of rows
  int cols = 0;             // number of columns
  std::vector<float> data;  // [rows * cols], row-major
  float at(int r, int c) const { return data[static_cast<size_t>(r) * cols + c]; }
};

/// y = W x + b.
struct Dense {
  Matrix w;              // [out, in]; with spectral norm, the normalised weight W / σ
  std::vector<float> b;  // [out]
  int in() const { return w.cols; }
  int out() const { return w.rows; }
};

/// λ deduplication runs only while a batch has at most this many distinct λ rows.
constexpr int kMaxDistinctLambda = 128;

/// Every weight of a deterministic actor, as the equations use them:
///   mlp:  h_{l+1} = tanh(W_l h_l + b_l), h_0 = [obs, lam]; mean = W_L h_L + b_L
///   hyper: z = tanh(T_1 tanh(T_0 lam + c_0) + c_1);  c = head(z)                     (trunk, head)
///   film: h_{l+1} = tanh((1 + 0.1 c_scale_l) ⊙ (W_l h_l + b_l) + 0.1 c_shift_l), h_0 = obs;
///         c = [scale_0, shift_0, scale_1, shift_1, ...], each hidden[l] wide
///   lora: h_{l+1} = tanh(W_l h_l + b_l + U_l (((V_l^T h_l) ⊙ r_l))), r = c / n_r = [r_0, r_1, ...]
struct ActorSnapshot {
  std::string kind;             // mlp | film | lora
  std::string architecture;     // architecture_name() of the config, e.g. "lora16_hc"
  Dims dims;                    // obs/lam/act sizes
  int rank = 0;                 // n_r (lora), 0 otherwise
  std::vector<Dense> main;      // hidden layers then the action head; main.size() = hidden + 1
  std::vector<Dense> trunk;     // hypernetwork trunk (2 tanh layers); empty for mlp
  Dense head;                   // hypernetwork head of the actor; empty for mlp
  std::vector<Matrix> lora_u;   // per hidden layer: U_l [out_l, n_r]; empty unless lora
  std::vector<Matrix> lora_v;   // per hidden layer: V_l [in_l, n_r]
  std::vector<float> log_std;   // [act] state-independent log standard deviation
  std::string squash = "none";  // model.action_squash: "tanh" acts with tanh(mean), "none" mean
  int dedup_min_batch = 0;      // batches of at least this many rows run the hypernetwork once per
                            // distinct λ row (0: never); exported so TorchScript computes the same

  /// Hypernetwork conditioning c(λ) (the head output, before the 0.1 or 1/n_r scaling) for one λ,
  /// evaluated in double. Empty for mlp.
  std::vector<double> conditioning(const float* lam) const;
  /// Reference forward for one sample in double (slow, for tests and analysis): the Gaussian's
  /// mean, out: [act] (the action is squash_actions of it).
  void forward_reference(const float* obs, const float* lam, double* out) const;
};

/// The actions the environment receives from Gaussian samples or means `a` [count], in place:
/// tanh(a) for squash "tanh", a unchanged for "none" (docs/model.md §9).
void squash_actions(const std::string& squash, float* a, int64_t count);

}  // namespace hyperrl::nn
