// MLP and hypernetwork (FiLM / LoRA, ±HC) actor-critics, the diagonal Gaussian, SB3 init and weight
// files. Paper §III-A, §IV-A; docs/model.md §9 Policies and PPO; SB3 ActorCriticPolicy
// (ortho_init, DiagGaussianDistribution).
#include "hyperrl/nn/actor_critic.h"

#include <torch/csrc/jit/serialization/pickle.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <set>

#include "hyperrl/config/config.h"
#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/nn/layers.h"

namespace hyperrl::nn {

namespace {

constexpr const char* kWeightsFormat = "hyperrl-policy-weights-v1";
const double kLog2Pi = std::log(2.0 * M_PI);

void check_inputs(const Dims& d, const torch::Tensor& obs, const torch::Tensor& lam) {
  TORCH_CHECK(obs.dim() == 2 && obs.size(1) == d.obs, "obs must be [B, ", d.obs, "], got ",
              obs.sizes());
  if (d.lam > 0)
    TORCH_CHECK(
        lam.defined() && lam.dim() == 2 && lam.size(0) == obs.size(0) && lam.size(1) == d.lam,
        "lam must be [B, ", d.lam, "] with B = ", obs.size(0));
}

}  // namespace

bool distinct_lambda_rows(const torch::Tensor& lam, torch::Tensor& first, torch::Tensor& inverse) {
  if (lam.scalar_type() != torch::kFloat32 || !lam.device().is_cpu() || lam.size(1) > 16)
    return false;
  const torch::Tensor l = lam.contiguous();
  const float* p = l.data_ptr<float>();
  const int64_t b = l.size(0), k = l.size(1);
  constexpr int kSlots = 4 * kMaxDistinctLambda;  // power of two
  int slot_id[kSlots];
  std::fill(slot_id, slot_id + kSlots, -1);
  std::vector<int64_t> reps;  // first row of each distinct value
  std::vector<int64_t> id(static_cast<size_t>(b));
  auto same = [&](int64_t r, int64_t q) {
    for (int64_t j = 0; j < k; ++j)
      if (p[r * k + j] != p[q * k + j]) return false;  // == merges -0 and +0, as unique_dim does
    return true;
  };
  for (int64_t r = 0; r < b; ++r) {
    uint64_t h = 1469598103934665603ull;  // FNV-1a over the row's bits (+0 for -0)
    for (int64_t j = 0; j < k; ++j) {
      const float v = p[r * k + j] + 0.0f;
      uint32_t bits;
      std::memcpy(&bits, &v, 4);
      h = (h ^ bits) * 1099511628211ull;
    }
    int slot = static_cast<int>(h & (kSlots - 1));
    for (;;) {
      if (slot_id[slot] < 0) {
        if (static_cast<int>(reps.size()) == kMaxDistinctLambda) return false;
        slot_id[slot] = static_cast<int>(reps.size());
        reps.push_back(r);
        break;
      }
      if (same(reps[slot_id[slot]], r)) break;
      slot = (slot + 1) & (kSlots - 1);
    }
    id[r] = slot_id[slot];
  }
  // Sort the distinct rows lexicographically; renumber.
  std::vector<int> order(reps.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return std::lexicographical_compare(p + reps[x] * k, p + reps[x] * k + k, p + reps[y] * k,
                                        p + reps[y] * k + k);
  });
  std::vector<int64_t> rank(reps.size()), first_sorted(reps.size());
  for (size_t i = 0; i < order.size(); ++i) {
    rank[order[i]] = static_cast<int64_t>(i);
    first_sorted[i] = reps[order[i]];
  }
  first = torch::tensor(first_sorted, torch::kLong);
  inverse = torch::empty({b}, torch::kLong);
  int64_t* inv = inverse.data_ptr<int64_t>();
  for (int64_t r = 0; r < b; ++r) inv[r] = rank[id[r]];
  return true;
}

namespace {

// ---------------------------------------------------------------------------------------------
// MLP: actor and critic on [obs, λ].
class MlpActorCriticImpl : public ActorCriticImpl {
 public:
  MlpActorCriticImpl(const ModelConfig& cfg, const Dims& dims) : ActorCriticImpl(cfg, dims) {
    const int in = dims.obs + dims.lam;
    actor_ = register_module(
        "actor",
        MainNet(MainNetOptions(in, cfg.hidden, dims.act).spectral_norm(cfg.spectral_norm)));
    critic_ = register_module(
        "critic", MainNet(MainNetOptions(in, cfg.hidden, 1).spectral_norm(cfg.spectral_norm)));
    actor_->reset(0.01, true);
    critic_->reset(1.0, true);
  }

  torch::Tensor action_mean(const torch::Tensor& obs, const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    return actor_->forward(input(obs, lam));
  }
  torch::Tensor value(const torch::Tensor& obs, const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    return critic_->forward(input(obs, lam)).squeeze(-1);
  }
  std::pair<torch::Tensor, torch::Tensor> mean_and_value(const torch::Tensor& obs,
                                                         const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    const torch::Tensor x = input(obs, lam);
    return {actor_->forward(x), critic_->forward(x).squeeze(-1)};
  }

  ActorSnapshot actor_snapshot() override {
    ActorSnapshot s = base_snapshot();
    for (auto& l : actor_->layers) s.main.push_back(l->snapshot());
    return s;
  }

 private:
  torch::Tensor input(const torch::Tensor& obs, const torch::Tensor& lam) const {
    return dims_.lam > 0 ? torch::cat({obs, lam}, 1) : obs;
  }
  ActorSnapshot base_snapshot() {
    ActorSnapshot s;
    s.kind = cfg_.kind;
    s.architecture = architecture();
    s.dims = dims_;
    s.squash = cfg_.action_squash;
    const torch::Tensor ls = log_std.detach().contiguous();
    s.log_std.assign(ls.data_ptr<float>(), ls.data_ptr<float>() + ls.numel());
    return s;
  }

  MainNet actor_{nullptr}, critic_{nullptr};
};

// ---------------------------------------------------------------------------------------------
// FiLM / LoRA: a shared trunk, one head per conditioned network; the critic is conditioned (+HC) or
// the plain MLP critic on [obs, λ].
class HyperActorCriticImpl : public ActorCriticImpl {
 public:
  HyperActorCriticImpl(const ModelConfig& cfg, const Dims& dims) : ActorCriticImpl(cfg, dims) {
    const int rank = cfg.kind == "lora" ? cfg.lora_rank : 0;
    auto conditioned = [&](int out) {
      return MainNetOptions(dims.obs, cfg.hidden, out)
          .mode(cfg.kind)
          .rank(rank)
          .spectral_norm(cfg.spectral_norm);
    };
    trunk_ = register_module("trunk", HyperTrunk(HyperTrunkOptions(dims.lam, cfg.hyper_hidden)));
    actor_ = register_module("actor", MainNet(conditioned(dims.act)));
    actor_head_ = register_module(
        "actor_head", SnLinear(SnLinearOptions(cfg.hyper_hidden, actor_->modulation_dim())));
    if (cfg.hyper_critic) {
      critic_ = register_module("critic", MainNet(conditioned(1)));
      critic_head_ = register_module(
          "critic_head", SnLinear(SnLinearOptions(cfg.hyper_hidden, critic_->modulation_dim())));
    } else {
      critic_ = register_module(
          "critic",
          MainNet(
              MainNetOptions(dims.obs + dims.lam, cfg.hidden, 1).spectral_norm(cfg.spectral_norm)));
    }
    // SB3 init: orthogonal √2 on the trunk (and the heads: hyper_head_gain), 0.01 / 1 output gains.
    trunk_->l0->reset_orthogonal(std::sqrt(2.0));
    trunk_->l1->reset_orthogonal(std::sqrt(2.0));
    actor_head_->reset_orthogonal(cfg.hyper_head_gain);
    if (critic_head_) critic_head_->reset_orthogonal(cfg.hyper_head_gain);
    actor_->reset(0.01, cfg.lora_zero_u);
    critic_->reset(1.0, cfg.lora_zero_u);
  }

  torch::Tensor action_mean(const torch::Tensor& obs, const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    return actor_->forward(obs, modulations(lam, true, false).first);
  }
  torch::Tensor value(const torch::Tensor& obs, const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    if (!cfg_.hyper_critic) return critic_->forward(torch::cat({obs, lam}, 1)).squeeze(-1);
    return critic_->forward(obs, modulations(lam, false, true).second).squeeze(-1);
  }
  std::pair<torch::Tensor, torch::Tensor> mean_and_value(const torch::Tensor& obs,
                                                         const torch::Tensor& lam) override {
    check_inputs(dims_, obs, lam);
    const auto mods = modulations(lam, true, cfg_.hyper_critic);
    torch::Tensor mean = actor_->forward(obs, mods.first);
    torch::Tensor value = cfg_.hyper_critic ? critic_->forward(obs, mods.second)
                                            : critic_->forward(torch::cat({obs, lam}, 1));
    return {mean, value.squeeze(-1)};
  }

  ActorSnapshot actor_snapshot() override {
    ActorSnapshot s;
    s.kind = cfg_.kind;
    s.architecture = architecture();
    s.dims = dims_;
    s.rank = cfg_.kind == "lora" ? cfg_.lora_rank : 0;
    s.squash = cfg_.action_squash;
    s.dedup_min_batch = cfg_.dedup_lambda ? cfg_.dedup_min_batch : 0;
    for (auto& l : actor_->layers) s.main.push_back(l->snapshot());
    s.trunk = {trunk_->l0->snapshot(), trunk_->l1->snapshot()};
    s.head = actor_head_->snapshot();
    torch::NoGradGuard no_grad;
    for (size_t l = 0; l < actor_->lora_u.size(); ++l) {
      for (auto* pair : {&actor_->lora_u[l], &actor_->lora_v[l]}) {
        const torch::Tensor t = pair->detach().contiguous();
        Matrix m;
        m.rows = static_cast<int>(t.size(0));
        m.cols = static_cast<int>(t.size(1));
        m.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
        (pair == &actor_->lora_u[l] ? s.lora_u : s.lora_v).push_back(std::move(m));
      }
    }
    const torch::Tensor ls = log_std.detach().contiguous();
    s.log_std.assign(ls.data_ptr<float>(), ls.data_ptr<float>() + ls.numel());
    return s;
  }

 private:
  // Modulations of the actor and/or critic for each row of lam. With dedup, the trunk and heads run
  // once per distinct λ row and the results are gathered back (gradients flow through the gather).
  std::pair<torch::Tensor, torch::Tensor> modulations(const torch::Tensor& lam, bool actor,
                                                      bool critic) {
    torch::Tensor rows = lam, first, inverse;
    const bool dedup = cfg_.dedup_lambda && lam.size(0) >= cfg_.dedup_min_batch &&
                       distinct_lambda_rows(lam, first, inverse);
    if (dedup) rows = lam.index_select(0, first);
    const torch::Tensor z = trunk_->forward(rows);
    auto make = [&](SnLinear& head, MainNet& net) {
      torch::Tensor m = net->modulation(head->forward(z));
      return dedup ? m.index_select(0, inverse) : m;
    };
    std::pair<torch::Tensor, torch::Tensor> out;
    if (actor) out.first = make(actor_head_, actor_);
    if (critic) out.second = make(critic_head_, critic_);
    return out;
  }

  HyperTrunk trunk_{nullptr};
  MainNet actor_{nullptr}, critic_{nullptr};
  SnLinear actor_head_{nullptr}, critic_head_{nullptr};
};

// ---------------------------------------------------------------------------------------------
// Weight files.

std::vector<std::pair<std::string, torch::Tensor>> named_state(ActorCriticImpl& m) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : m.named_parameters()) out.emplace_back(p.key(), p.value());
  for (const auto& b : m.named_buffers()) out.emplace_back(b.key(), b.value());
  return out;
}

// A weights file's bytes (pickle_load wants a vector), read straight into one.
std::vector<char> read_weights_file(const std::string& path) {
  return read_file_bytes(path, kMaxPolicyFileBytes);
}

// The decoded top-level dict of a weights file.
struct Decoded {
  std::string architecture, model_yaml;
  Dims dims;
  c10::IValue tensors;  // {name: tensor}
};

Decoded decode(const std::vector<char>& bytes, const std::string& what) {
  verify_archive(std::string_view(bytes.data(), bytes.size()), what);  // before LibTorch reads it
  Decoded d;
  try {
    const c10::IValue top = torch::jit::pickle_load(bytes);
    if (!top.isGenericDict()) throw CheckpointError(what + ": not a hyperrl weights file");
    const auto dict = top.toGenericDict();
    if (!dict.contains("format") || !dict.at("format").isString() ||
        dict.at("format").toStringRef() != kWeightsFormat)
      throw CheckpointError(what +
                            ": not a hyperrl weights file (format tag missing or different)");
    d.architecture = dict.at("architecture").toStringRef();
    d.model_yaml = dict.at("model_yaml").toStringRef();
    const auto dims = dict.at("dims").toIntList();
    if (dims.size() != 3) throw CheckpointError(what + ": dims entry must have 3 values");
    d.dims = Dims{static_cast<int>(dims.get(0)), static_cast<int>(dims.get(1)),
                  static_cast<int>(dims.get(2))};
    d.tensors = dict.at("tensors");
    if (!d.tensors.isGenericDict()) throw CheckpointError(what + ": 'tensors' entry is not a dict");
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::exception& e) {
    // c10::Error from the unpickler on truncated/corrupt data, or a wrong entry type.
    std::string msg = e.what();
    msg = msg.substr(0, msg.find('\n'));
    throw CheckpointError(what + ": corrupt or truncated weights file (" + msg + ")");
  }
  return d;
}

void copy_tensors(ActorCriticImpl& model, const Decoded& d, const std::string& what) {
  if (d.architecture != model.architecture())
    throw CheckpointError(what + ": holds architecture '" + d.architecture + "', the model is '" +
                          model.architecture() + "'");
  const Dims& md = model.dims();
  if (d.dims.obs != md.obs || d.dims.lam != md.lam || d.dims.act != md.act)
    throw CheckpointError(what + ": dims differ from the model's");
  torch::NoGradGuard no_grad;
  std::set<std::string> seen;
  const auto stored = d.tensors.toGenericDict();
  for (auto& [name, tensor] : named_state(model)) {
    if (!stored.contains(name)) throw CheckpointError(what + ": tensor '" + name + "' is missing");
    const c10::IValue v = stored.at(name);
    if (!v.isTensor()) throw CheckpointError(what + ": entry '" + name + "' is not a tensor");
    const torch::Tensor src = v.toTensor();
    if (src.scalar_type() != tensor.scalar_type() || src.layout() != torch::kStrided)
      throw CheckpointError(what + ": tensor '" + name + "' has dtype " +
                            std::string(c10::toString(src.scalar_type())) + ", the model expects " +
                            std::string(c10::toString(tensor.scalar_type())));
    if (src.sizes() != tensor.sizes())
      throw CheckpointError(what + ": tensor '" + name + "' has shape " + c10::str(src.sizes()) +
                            ", the model expects " + c10::str(tensor.sizes()));
    tensor.copy_(src);
    seen.insert(name);
  }
  if (seen.size() != stored.size())
    throw CheckpointError(what + ": holds tensors the model does not have");
}

}  // namespace

// ---------------------------------------------------------------------------------------------
torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& actions) {
  const torch::Tensor z = (actions - mean) * torch::exp(-log_std);
  return (-0.5 * z.pow(2) - log_std - 0.5 * kLog2Pi).sum(-1);
}

torch::Tensor gaussian_entropy(const torch::Tensor& log_std) {
  return (0.5 + 0.5 * kLog2Pi + log_std).sum();
}

ActorCriticImpl::ActorCriticImpl(ModelConfig cfg, Dims dims) : cfg_(std::move(cfg)), dims_(dims) {
  validate(cfg_, dims_);
  log_std = register_parameter("log_std", torch::full({dims_.act}, cfg_.log_std_init));
}

std::pair<torch::Tensor, torch::Tensor> ActorCriticImpl::mean_and_value(const torch::Tensor& obs,
                                                                        const torch::Tensor& lam) {
  return {action_mean(obs, lam), value(obs, lam)};
}

Evaluation ActorCriticImpl::evaluate(const torch::Tensor& obs, const torch::Tensor& lam,
                                     const torch::Tensor& actions) {
  auto [mean, value] = mean_and_value(obs, lam);
  TORCH_CHECK(actions.sizes() == mean.sizes(), "actions must be [B, ", dims_.act, "], got ",
              actions.sizes());
  Evaluation e;
  e.log_prob = gaussian_log_prob(mean, log_std, actions);
  e.entropy = gaussian_entropy(log_std).expand({obs.size(0)});
  e.value = value;
  e.mean = mean;
  return e;
}

ParamCount ActorCriticImpl::parameter_count() const {
  ParamCount c;
  for (const auto& p : parameters()) c.real += p.numel();
  const int64_t full_in = dims_.obs + dims_.lam;
  c.sb3_equivalent = c.real;
  if (cfg_.kind != "mlp") {
    c.sb3_equivalent += full_in * dims_.act + dims_.act;
    if (cfg_.hyper_critic) c.sb3_equivalent += full_in + 1;
  }
  return c;
}

std::shared_ptr<ActorCriticImpl> make_actor_critic(const ModelConfig& cfg, const Dims& dims) {
  validate(cfg, dims);
  if (cfg.kind == "mlp") return std::make_shared<MlpActorCriticImpl>(cfg, dims);
  return std::make_shared<HyperActorCriticImpl>(cfg, dims);
}

std::vector<char> serialize_weights(ActorCriticImpl& model) {
  c10::Dict<std::string, at::Tensor> tensors;
  for (auto& [name, t] : named_state(model)) tensors.insert(name, t.detach().clone());
  c10::impl::GenericDict top(c10::StringType::get(), c10::AnyType::get());
  top.insert(std::string("format"), std::string(kWeightsFormat));
  top.insert(std::string("architecture"), model.architecture());
  ModelConfig cfg = model.config();
  top.insert(std::string("model_yaml"), config::to_yaml(cfg));
  const Dims& d = model.dims();
  top.insert(std::string("dims"), c10::List<int64_t>({d.obs, d.lam, d.act}));
  top.insert(std::string("tensors"), tensors);
  const std::vector<char> raw = torch::jit::pickle_save(c10::IValue(top));
  const std::string sealed = seal_archive(std::string_view(raw.data(), raw.size()));
  return std::vector<char>(sealed.begin(), sealed.end());
}

void save_weights(ActorCriticImpl& model, const std::string& path) {
  const std::vector<char> bytes = serialize_weights(model);
  write_file_atomic(path, std::string_view(bytes.data(), bytes.size()));
}

void deserialize_weights(ActorCriticImpl& model, const std::vector<char>& bytes,
                         const std::string& what) {
  copy_tensors(model, decode(bytes, what), what);
}

void load_weights(ActorCriticImpl& model, const std::string& path) {
  deserialize_weights(model, read_weights_file(path), "weights file '" + path + "'");
}

LoadedPolicy load_policy_bytes(const std::vector<char>& bytes, const std::string& what) {
  const Decoded d = decode(bytes, what);
  LoadedPolicy p;
  try {
    const config::Document doc = config::Document::parse(d.model_yaml, what + " (model)");
    config::read(doc, "", false, [&](config::Visitor& v) { p.config.visit(v); });
  } catch (const Error& e) {
    throw CheckpointError(what + ": stored model config is invalid: " + e.what());
  }
  p.dims = d.dims;
  try {
    p.model = make_actor_critic(p.config, p.dims);
  } catch (const Error& e) {
    throw CheckpointError(what + ": " + e.what());
  }
  copy_tensors(*p.model, d, what);
  p.model->eval();
  return p;
}

LoadedPolicy load_policy(const std::string& path) {
  return load_policy_bytes(read_weights_file(path), "weights file '" + path + "'");
}

std::string find_policy_weights(const std::string& run_or_checkpoint) {
  namespace fs = std::filesystem;
  const fs::path p(run_or_checkpoint);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p.string();
  if (!fs::is_directory(p, ec))
    throw CheckpointError("'" + run_or_checkpoint +
                          "' is neither a run directory nor a weights file");
  if (fs::is_regular_file(p / "policy.weights", ec)) return (p / "policy.weights").string();
  std::vector<fs::path> found;
  if (fs::is_directory(p / "checkpoints", ec))
    for (const auto& e : fs::directory_iterator(p / "checkpoints", ec))
      if (e.is_directory() && fs::is_regular_file(e.path() / "policy.weights", ec))
        found.push_back(e.path() / "policy.weights");
  if (found.empty())
    throw CheckpointError("run directory '" + run_or_checkpoint +
                          "' has no policy.weights (looked at the top and in checkpoints/*/)");
  std::sort(found.begin(), found.end());
  return found.back().string();
}

}  // namespace hyperrl::nn
