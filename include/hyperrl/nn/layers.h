// Building blocks of the policies (Options + Impl + TORCH_MODULE): a Linear layer with optional
// spectral normalisation (Miyato et al. 2018), the hypernetwork trunk, and the main network in its
// plain, FiLM (Perez et al. 2018) and LoRA (Hu et al. 2022) forms. Paper §III-A; docs/model.md §9.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <string>
#include <vector>

#include "hyperrl/nn/snapshot.h"

namespace hyperrl::nn {

/// y = x Wᵀ + b, W [out, in]. With spectral_norm, W is replaced by W / σ(W), σ estimated by power
/// iteration with persistent buffers sn_u [out], sn_v [in]: one iteration per forward while
/// training with grad mode on (as torch.nn.utils.spectral_norm), none otherwise.
struct SnLinearOptions {
  SnLinearOptions(int in, int out) : in_(in), out_(out) {}
  TORCH_ARG(int, in);   // input features
  TORCH_ARG(int, out);  // output features
  TORCH_ARG(bool, spectral_norm) = false;
};

class SnLinearImpl : public torch::nn::Module {
 public:
  explicit SnLinearImpl(const SnLinearOptions& options);
  torch::Tensor forward(const torch::Tensor& x);
  /// W, or W / σ with the stored power-iteration vectors (no update).
  torch::Tensor effective_weight();
  /// SB3 init: orthogonal W with `gain`, zero bias; re-runs 15 power iterations when normalised.
  void reset_orthogonal(double gain);
  Dense snapshot();

  SnLinearOptions options;
  torch::Tensor weight;  // [out, in]
  torch::Tensor bias;    // [out]
  torch::Tensor sn_u;    // [out] (buffer, spectral norm only)
  torch::Tensor sn_v;    // [in]  (buffer, spectral norm only)

 private:
  void power_iteration(int steps);
};
TORCH_MODULE(SnLinear);

/// The hypernetwork trunk: λ [B, lam] -> tanh(T1 tanh(T0 λ + c0) + c1) [B, width].
struct HyperTrunkOptions {
  HyperTrunkOptions(int lam, int width) : lam_(lam), width_(width) {}
  TORCH_ARG(int, lam);    // failure-vector entries
  TORCH_ARG(int, width);  // hidden width of both layers
};

class HyperTrunkImpl : public torch::nn::Module {
 public:
  explicit HyperTrunkImpl(const HyperTrunkOptions& options);
  torch::Tensor forward(const torch::Tensor& lam);

  HyperTrunkOptions options;
  SnLinear l0{nullptr}, l1{nullptr};
};
TORCH_MODULE(HyperTrunk);

/// The main network in = h_0 -> hidden... -> out, tanh on the hidden layers, conditioned per row:
///   plain: no conditioning;
///   film:  h_{l+1} = tanh(s_l ⊙ (W_l h_l + b_l) + t_l), modulation [B, 2·Σhidden] = [s_0, t_0,
///   s_1, t_1, ...]
///          with s = 1 + 0.1 p_scale, t = 0.1 p_shift (film_modulation() builds it from the head
///          output);
///   lora:  h_{l+1} = tanh(h_l W_lᵀ + b_l + ((h_l V_l) ⊙ r_l) U_lᵀ), modulation [B, L·n_r] = [r_0,
///   r_1, ...]
///          with r = head / n_r (lora_modulation()). Never forms per-row weight matrices.
struct MainNetOptions {
  MainNetOptions(int in, std::vector<int> hidden, int out)
      : in_(in), hidden_(std::move(hidden)), out_(out) {}
  TORCH_ARG(int, in);
  TORCH_ARG(std::vector<int>, hidden);
  TORCH_ARG(int, out);
  TORCH_ARG(std::string, mode) = "plain";  // plain | film | lora
  TORCH_ARG(int, rank) = 0;                // n_r (lora)
  TORCH_ARG(bool, spectral_norm) = false;  // on the hidden layers
};

class MainNetImpl : public torch::nn::Module {
 public:
  explicit MainNetImpl(const MainNetOptions& options);
  /// x [B, in], modulation [B, modulation_dim()] (undefined for plain) -> [B, out].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& modulation = {});
  /// Width of the hypernetwork head this network needs (film 2·Σhidden, lora L·n_r, plain 0).
  int modulation_dim() const;
  /// Head output -> modulation (film: 1 + 0.1 p / 0.1 p; lora: p / n_r).
  torch::Tensor modulation(const torch::Tensor& head_out) const;
  /// SB3 init of the main layers (orthogonal √2 hidden, `out_gain` on the output layer, zero
  /// biases) and of U, V (V ~ U(-1/√in, 1/√in); U = 0 when zero_u, else U(-1/√n_r, 1/√n_r)).
  void reset(double out_gain, bool zero_u);

  MainNetOptions options;
  std::vector<SnLinear> layers;       // hidden layers then the output layer
  std::vector<torch::Tensor> lora_u;  // U_l [hidden_l, n_r]
  std::vector<torch::Tensor> lora_v;  // V_l [in_l, n_r]
  torch::Tensor film_offset;  // [modulation_dim]: 1 at scale entries, 0 at shift (not saved)
};
TORCH_MODULE(MainNet);

}  // namespace hyperrl::nn
