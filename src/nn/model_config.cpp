// The `model:` section and architecture arithmetic (parameter counts of Table IV, FLOPs).
// Reference: paper §III-A, §IV-A, Table IV; docs/model.md §9 Policies and PPO.
#include "hyperrl/nn/model_config.h"

#include <numeric>

#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"

namespace hyperrl::nn {

void ModelConfig::visit(config::Visitor& v) {
  v.field("kind", kind, config::one_of({"mlp", "film", "lora"}));
  v.field("lora_rank", lora_rank, config::range(1, kMaxWidth));
  v.field("hyper_critic", hyper_critic);
  v.field("spectral_norm", spectral_norm);
  // bounds that keep a typo from asking for terabytes (docs/hardening.md, "Resource bounds")
  config::Rule widths = config::range(1, kMaxWidth);
  widths.non_empty = true;
  widths.max_size = kMaxLayers;
  v.field("hidden", hidden, widths);
  v.field("hyper_hidden", hyper_hidden, config::range(1, kMaxWidth));
  v.field("log_std_init", log_std_init, config::range(-20.0, 2.0));
  v.field("lora_zero_u", lora_zero_u);
  v.field("action_squash", action_squash, config::one_of({"none", "tanh"}));
  v.field("hyper_head_gain", hyper_head_gain, config::positive());
  v.field("dedup_lambda", dedup_lambda);
  v.field("dedup_min_batch", dedup_min_batch, config::at_least(1));
  if (v.reading() && kind == "mlp" && hyper_critic)
    v.fail("hyper_critic", "needs kind film or lora (the mlp critic already sees λ), got true");
}

void validate(const ModelConfig& cfg, const Dims& dims) {
  auto bad = [&](const std::string& what) { throw Error("model: " + what); };
  if (cfg.kind != "mlp" && cfg.kind != "film" && cfg.kind != "lora")
    bad("kind must be one of mlp, film, lora, got '" + cfg.kind + "'");
  if (dims.obs < 1 || dims.act < 1 || dims.lam < 0)
    bad("dims must have obs >= 1, act >= 1, lam >= 0, got obs " + std::to_string(dims.obs) +
        ", lam " + std::to_string(dims.lam) + ", act " + std::to_string(dims.act));
  if (cfg.hidden.empty()) bad("hidden must list at least one layer width");
  for (int h : cfg.hidden)
    if (h < 1) bad("hidden widths must be >= 1, got " + std::to_string(h));
  if (cfg.kind != "mlp") {
    if (dims.lam < 1) bad("kind " + cfg.kind + " needs a failure vector (lam >= 1), got lam 0");
    if (cfg.hyper_hidden < 1) bad("hyper_hidden must be >= 1");
  } else if (cfg.hyper_critic) {
    bad("hyper_critic needs kind film or lora");
  }
  if (cfg.action_squash != "none" && cfg.action_squash != "tanh")
    bad("action_squash must be none or tanh, got '" + cfg.action_squash + "'");
  if (cfg.kind == "lora" && cfg.lora_rank < 1)
    bad("lora_rank must be >= 1, got " + std::to_string(cfg.lora_rank));
}

namespace {

// Parameters of Linear(in, out).
int64_t linear_params(int64_t in, int64_t out) { return in * out + out; }

// Parameters of a main network in -> hidden... -> out.
int64_t main_params(int64_t in, const std::vector<int>& hidden, int64_t out) {
  int64_t n = 0, prev = in;
  for (int h : hidden) {
    n += linear_params(prev, h);
    prev = h;
  }
  return n + linear_params(prev, out);
}

// Width of the hypernetwork head a conditioned main network needs.
int64_t modulation_width(const ModelConfig& cfg) {
  const int64_t sum = std::accumulate(cfg.hidden.begin(), cfg.hidden.end(), int64_t{0});
  return cfg.kind == "film" ? 2 * sum : static_cast<int64_t>(cfg.hidden.size()) * cfg.lora_rank;
}

// LoRA factors U_l [out_l, r] and V_l [in_l, r] of a main network's hidden layers.
int64_t lora_params(int64_t in, const std::vector<int>& hidden, int64_t rank) {
  int64_t n = 0, prev = in;
  for (int h : hidden) {
    n += (prev + h) * rank;
    prev = h;
  }
  return n;
}

}  // namespace

ParamCount count_parameters(const ModelConfig& cfg, const Dims& dims) {
  validate(cfg, dims);
  const int64_t full_in = dims.obs + dims.lam;
  ParamCount c;
  c.real = dims.act;  // log_std
  if (cfg.kind == "mlp") {
    c.real += main_params(full_in, cfg.hidden, dims.act) + main_params(full_in, cfg.hidden, 1);
    c.sb3_equivalent = c.real;
    return c;
  }
  const int64_t hh = cfg.hyper_hidden, head = linear_params(hh, modulation_width(cfg));
  const int64_t lora = cfg.kind == "lora" ? lora_params(dims.obs, cfg.hidden, cfg.lora_rank) : 0;
  c.real += linear_params(dims.lam, hh) + linear_params(hh, hh);        // trunk
  c.real += main_params(dims.obs, cfg.hidden, dims.act) + head + lora;  // actor
  if (cfg.hyper_critic)
    c.real += main_params(dims.obs, cfg.hidden, 1) + head + lora;  // conditioned critic
  else
    c.real += main_params(full_in, cfg.hidden, 1);  // plain critic on [obs, λ]
  // SB3's ActorCriticPolicy still builds action_net (and value_net) on the flattened features.
  c.sb3_equivalent = c.real + linear_params(full_in, dims.act) +
                     (cfg.hyper_critic ? linear_params(full_in, 1) : 0);
  return c;
}

int64_t actor_flops(const ModelConfig& cfg, const Dims& dims) {
  validate(cfg, dims);
  auto dense = [](int64_t in, int64_t out) { return 2 * in * out + out; };
  const bool hyper = cfg.kind != "mlp";
  int64_t f = 0, prev = hyper ? dims.obs : dims.obs + dims.lam;
  for (int h : cfg.hidden) {
    f += dense(prev, h);
    if (cfg.kind == "lora") f += 2 * prev * cfg.lora_rank + 2 * cfg.lora_rank * h;  // x V, (.) Uᵀ
    prev = h;
  }
  f += dense(prev, dims.act);
  if (hyper) {
    f += dense(dims.lam, cfg.hyper_hidden) + dense(cfg.hyper_hidden, cfg.hyper_hidden);
    f += dense(cfg.hyper_hidden, modulation_width(cfg));
  }
  return f;
}

std::string architecture_name(const ModelConfig& cfg) {
  std::string name = cfg.kind;
  if (cfg.kind == "lora") name += std::to_string(cfg.lora_rank);
  if (cfg.hyper_critic) name += "_hc";
  if (cfg.spectral_norm) name += "_sn";
  return name;
}

}  // namespace hyperrl::nn
