// Policy building blocks: spectral-normalised Linear (Miyato et al. 2018, as
// torch.nn.utils.spectral_norm), hypernetwork trunk, and the plain / FiLM / LoRA main network.
// Paper §III-A; docs/model.md §9.
#include "hyperrl/nn/layers.h"

#include <torch/torch.h>

#include <numeric>

namespace hyperrl::nn {

namespace {

constexpr double kSnEps = 1e-12;  // as torch.nn.utils.spectral_norm

torch::Tensor normalized(const torch::Tensor& x) { return x / x.norm().clamp_min(kSnEps); }

Matrix to_matrix(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  Matrix m;
  m.rows = static_cast<int>(c.size(0));
  m.cols = static_cast<int>(c.size(1));
  m.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
SnLinearImpl::SnLinearImpl(const SnLinearOptions& o) : options(o) {
  TORCH_CHECK(o.in() >= 1 && o.out() >= 1, "SnLinear: sizes must be >= 1, got ", o.in(), "x",
              o.out());
  weight = register_parameter("weight", torch::empty({o.out(), o.in()}));
  bias = register_parameter("bias", torch::zeros({o.out()}));
  if (o.spectral_norm()) {
    sn_u = register_buffer("sn_u", torch::zeros({o.out()}));
    sn_v = register_buffer("sn_v", torch::zeros({o.in()}));
  }
  reset_orthogonal(1.0);
}

void SnLinearImpl::power_iteration(int steps) {
  torch::NoGradGuard no_grad;
  for (int i = 0; i < steps; ++i) {
    sn_v.copy_(normalized(torch::mv(weight.t(), sn_u)));
    sn_u.copy_(normalized(torch::mv(weight, sn_v)));
  }
}

void SnLinearImpl::reset_orthogonal(double gain) {
  torch::NoGradGuard no_grad;
  torch::nn::init::orthogonal_(weight, gain);
  bias.zero_();
  if (options.spectral_norm()) {
    sn_u.copy_(normalized(torch::randn({options.out()})));
    sn_v.copy_(normalized(torch::randn({options.in()})));
    power_iteration(15);
  }
}

torch::Tensor SnLinearImpl::effective_weight() {
  if (!options.spectral_norm()) return weight;
  // σ = uᵀ W v with u, v held constant (cloned: a later update must not touch saved tensors).
  const torch::Tensor u = sn_u.clone(), v = sn_v.clone();
  return weight / torch::dot(u, torch::mv(weight, v));
}

torch::Tensor SnLinearImpl::forward(const torch::Tensor& x) {
  if (options.spectral_norm() && is_training() && torch::GradMode::is_enabled()) power_iteration(1);
  return torch::linear(x, effective_weight(), bias);
}

Dense SnLinearImpl::snapshot() {
  torch::NoGradGuard no_grad;
  Dense d;
  d.w = to_matrix(effective_weight());
  const torch::Tensor b = bias.detach().contiguous();
  d.b.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
  return d;
}

// ---------------------------------------------------------------------------------------------
HyperTrunkImpl::HyperTrunkImpl(const HyperTrunkOptions& o) : options(o) {
  l0 = register_module("l0", SnLinear(SnLinearOptions(o.lam(), o.width())));
  l1 = register_module("l1", SnLinear(SnLinearOptions(o.width(), o.width())));
}

torch::Tensor HyperTrunkImpl::forward(const torch::Tensor& lam) {
  return torch::tanh(l1(torch::tanh(l0(lam))));
}

// ---------------------------------------------------------------------------------------------
MainNetImpl::MainNetImpl(const MainNetOptions& o) : options(o) {
  TORCH_CHECK(o.mode() == "plain" || o.mode() == "film" || o.mode() == "lora",
              "MainNet: mode must be plain, film or lora, got ", o.mode());
  TORCH_CHECK(o.mode() != "lora" || o.rank() >= 1, "MainNet: LoRA rank must be >= 1");
  int prev = o.in();
  for (size_t l = 0; l < o.hidden().size(); ++l) {
    const int h = o.hidden()[l];
    const std::string n = std::to_string(l);
    layers.push_back(register_module(
        "l" + n, SnLinear(SnLinearOptions(prev, h).spectral_norm(o.spectral_norm()))));
    if (o.mode() == "lora") {
      lora_u.push_back(register_parameter("lora_u" + n, torch::zeros({h, o.rank()})));
      lora_v.push_back(register_parameter("lora_v" + n, torch::zeros({prev, o.rank()})));
    }
    prev = h;
  }
  layers.push_back(register_module("out", SnLinear(SnLinearOptions(prev, o.out()))));
  if (o.mode() == "film") {
    std::vector<float> offset;
    for (int h : o.hidden()) {
      offset.insert(offset.end(), h, 1.0f);
      offset.insert(offset.end(), h, 0.0f);
    }
    film_offset = torch::tensor(offset);
  }
}

int MainNetImpl::modulation_dim() const {
  const auto& h = options.hidden();
  if (options.mode() == "film") return 2 * std::accumulate(h.begin(), h.end(), 0);
  if (options.mode() == "lora") return static_cast<int>(h.size()) * options.rank();
  return 0;
}

torch::Tensor MainNetImpl::modulation(const torch::Tensor& p) const {
  if (options.mode() == "film") {
    // [1 + 0.1 p_scale, 0.1 p_shift] per hidden layer.
    return p * 0.1 + film_offset;
  }
  if (options.mode() == "lora") return p / static_cast<double>(options.rank());
  return p;
}

torch::Tensor MainNetImpl::forward(const torch::Tensor& x, const torch::Tensor& mod) {
  const bool film = options.mode() == "film", lora = options.mode() == "lora";
  TORCH_CHECK(!(film || lora) || (mod.defined() && mod.dim() == 2 && mod.size(0) == x.size(0) &&
                                  mod.size(1) == modulation_dim()),
              "MainNet: modulation must be [B, ", modulation_dim(), "]");
  torch::Tensor h = x;
  const size_t hidden = layers.size() - 1;
  // The modulation's per-layer parts as one split, not a narrow each: its backward concatenates
  // their gradients once instead of zero-filling a full [B, modulation_dim] tensor per part and
  // summing them (the same values; 3 % of a FiLM + HC update's CPU went to those zero fills).
  std::vector<int64_t> sizes;
  for (size_t l = 0; l < hidden && (film || lora); ++l) {
    const int64_t w = options.hidden()[l];
    if (film) sizes.insert(sizes.end(), {w, w});  // scale, shift
    if (lora) sizes.push_back(options.rank());
  }
  const std::vector<torch::Tensor> parts =
      sizes.empty() ? std::vector<torch::Tensor>{} : mod.split_with_sizes(sizes, 1);
  for (size_t l = 0; l < hidden; ++l) {
    torch::Tensor z = layers[l]->forward(h);
    if (film) {
      z = torch::addcmul(parts[2 * l + 1], parts[2 * l], z);  // t + s ⊙ z
    } else if (lora) {
      z = torch::addmm(z, h.mm(lora_v[l]) * parts[l], lora_u[l].t());
    }
    h = torch::tanh(z);
  }
  return layers.back()->forward(h);
}

void MainNetImpl::reset(double out_gain, bool zero_u) {
  torch::NoGradGuard no_grad;
  for (size_t l = 0; l + 1 < layers.size(); ++l) layers[l]->reset_orthogonal(std::sqrt(2.0));
  layers.back()->reset_orthogonal(out_gain);
  for (size_t l = 0; l < lora_v.size(); ++l) {
    const double bv = 1.0 / std::sqrt(static_cast<double>(lora_v[l].size(0)));
    lora_v[l].uniform_(-bv, bv);
    if (zero_u) {
      lora_u[l].zero_();
    } else {
      const double bu = 1.0 / std::sqrt(static_cast<double>(options.rank()));
      lora_u[l].uniform_(-bu, bu);
    }
  }
}

}  // namespace hyperrl::nn
