// The `model:` config section and the architecture facts derived from it without building a
// network: parameter counts (ours and SB3-equivalent, the paper's Table IV), actor FLOPs.
// Reference: paper §III-A (FiLM, LoRA), §IV-A (architectures), Table IV; docs/model.md §9 Policies
// and PPO. No torch here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hyperrl::config {
class Visitor;
}

namespace hyperrl::nn {

/// YAML section `model:`. Selects the actor-critic architecture.
struct ModelConfig {
  std::string kind = "mlp";    // mlp | film | lora
  int lora_rank = 16;          // n_r, LoRA adaptation rank, >= 1 (kind lora only)
  bool hyper_critic = false;   // +HC: the critic is conditioned by the same trunk (film/lora)
  bool spectral_norm = false;  // spectral normalisation of the main networks' hidden layers
  std::vector<int> hidden = {64, 64};  // main-network hidden widths (actor and critic), each >= 1
  int hyper_hidden = 32;               // hypernetwork trunk width (two tanh layers), >= 1
  double log_std_init =
      -1.0;                 // initial log std of the Gaussian policy (SB3: 0; docs/assumptions.md)
  bool lora_zero_u = true;  // LoRA U = 0 at init (the policy starts as the base network)
  // what the environment receives of the Gaussian's sample u (mean μ when deterministic): none, u
  // itself (the environment clips it to [-1, 1]); tanh, tanh(u) (a squashed Gaussian)
  std::string action_squash = "none";
  double hyper_head_gain =
      1.4142135623730951;    // orthogonal gain of the hypernetwork heads (SB3: √2)
  bool dedup_lambda = true;  // run the hypernetwork once per distinct λ row of a batch
  int dedup_min_batch = 64;  // ... only for batches at least this large (rows), >= 1

  void visit(config::Visitor& v);
};

/// Input/output sizes, given by the task (the flight task's come from env/task_spec.h; Pendulum is
/// {3, 0, 1}, lam 0: kind mlp only). No defaults: a zero size is refused by validate().
struct Dims {
  int obs = 0;  // observation entries (normalised to [-1, 1])
  int lam = 0;  // failure-vector entries
  int act = 0;  // action entries
};

/// The largest layer width (hidden, hyper_hidden, lora_rank) and the most hidden layers a config
/// may ask for; the memory estimate (hyperrl config) bounds what they multiply to.
constexpr int kMaxWidth = 65536;
constexpr std::size_t kMaxLayers = 64;

/// Parameter counts of one actor-critic.
struct ParamCount {
  int64_t real = 0;  // trainable parameters of our module (log_std included)
  int64_t sb3_equivalent =
      0;  // plus SB3's unused heads: Linear(obs+lam, act), and Linear(obs+lam, 1) with +HC
};

/// Throws hyperrl::Error when the config cannot be built with these dims (unknown kind, lam 0 for a
/// hyper model, empty hidden list, rank < 1).
void validate(const ModelConfig& cfg, const Dims& dims);

/// Counts from the architecture alone (equal to counting the module's parameters; tested).
ParamCount count_parameters(const ModelConfig& cfg, const Dims& dims);

/// FLOPs of one deterministic actor forward for one sample: 2 per multiply-add of every matrix
/// product (hypernetwork and LoRA factors included) plus 1 per bias add. Elementwise modulation
/// and activations are not counted (they are < 2 % here). See docs/assumptions.md.
int64_t actor_flops(const ModelConfig& cfg, const Dims& dims);

/// Short architecture name: "mlp", "film", "film_hc", "lora16", "lora16_hc" (+ "_sn" with spectral
/// norm).
std::string architecture_name(const ModelConfig& cfg);

}  // namespace hyperrl::nn
