// The fused PPO loss with its closed-form gradients, and CAPS' smoothness terms (ppo_parts.h).
#include "ppo_parts.h"

#include <cmath>

#include "hyperrl/core/error.h"

namespace hyperrl::rl {

namespace {

const float kHalfLog2Pi = static_cast<float>(0.5 * std::log(2.0 * M_PI));

}  // namespace

LossSums fused_loss(const torch::Tensor& mean, const torch::Tensor& value,
                    const torch::Tensor& log_std, const RolloutTensors& mb, const PpoConfig& c,
                    bool normalize, double adv_mean, double adv_std, double divisor,
                    torch::Tensor& g_mean, torch::Tensor& g_value, torch::Tensor& g_log_std) {
  const int64_t B = mb.size(), A = mean.size(1);
  if (!g_mean.defined()) g_mean = torch::empty({B, A});
  if (!g_value.defined()) g_value = torch::empty({B});
  if (!g_log_std.defined()) g_log_std = torch::empty({A});
  g_mean.resize_({B, A});
  g_value.resize_({B});
  const float* mu = mean.data_ptr<float>();
  const float* v = value.data_ptr<float>();
  const float* ls = log_std.data_ptr<float>();
  const float* act = mb.actions.data_ptr<float>();
  const float* olp = mb.old_log_prob.data_ptr<float>();
  const float* ov = mb.old_values.data_ptr<float>();
  const float* adv = mb.advantages.data_ptr<float>();
  const float* ret = mb.returns.data_ptr<float>();
  float* gm = g_mean.data_ptr<float>();
  float* gv = g_value.data_ptr<float>();
  std::vector<float> inv_sigma(static_cast<size_t>(A)), z(static_cast<size_t>(A));
  std::vector<double> g_ls(static_cast<size_t>(A), 0.0);
  double entropy = 0;  // Σ_j (½ + ½ log 2π + log σ_j), the same for every sample
  for (int64_t j = 0; j < A; ++j) {
    inv_sigma[j] = std::exp(-ls[j]);
    entropy += 0.5 + 0.5 * std::log(2.0 * M_PI) + ls[j];
  }
  const float am = static_cast<float>(adv_mean), as = static_cast<float>(adv_std) + 1e-8f;
  const float lo = static_cast<float>(1 - c.clip_range), hi = static_cast<float>(1 + c.clip_range);
  const float eps = static_cast<float>(c.clip_range), cvf = static_cast<float>(c.clip_range_vf);
  const double pg_scale = -1.0 / divisor, vl_scale = -2.0 * c.vf_coef / divisor;
  const float bound = static_cast<float>(c.bound_coef / divisor);
  LossSums s;
  for (int64_t i = 0; i < B; ++i) {
    const float* a = act + i * A;
    const float* m = mu + i * A;
    float lp = 0;
    for (int64_t j = 0; j < A; ++j) {
      z[j] = (a[j] - m[j]) * inv_sigma[j];
      lp += -0.5f * (z[j] * z[j]) - ls[j] - kHalfLog2Pi;
    }
    const float log_ratio = lp - olp[i];
    const float ratio = std::exp(log_ratio);
    const float ai = normalize ? (adv[i] - am) / as : adv[i];
    const float l1 = ai * ratio, l2 = ai * std::min(std::max(ratio, lo), hi);
    s.pg -= std::min(l1, l2);
    s.kl += (ratio - 1.0f) - log_ratio;
    s.clipped += std::abs(ratio - 1.0f) > eps ? 1.0 : 0.0;
    const float g_lp = l1 <= l2 ? static_cast<float>(pg_scale * l1) : 0.0f;
    for (int64_t j = 0; j < A; ++j) {
      gm[i * A + j] = g_lp * z[j] * inv_sigma[j];
      g_ls[j] += static_cast<double>(g_lp) * (z[j] * z[j] - 1.0f);
    }
    if (bound > 0.0f) {  // + bound_coef Σ_j relu(μ − 1)² + relu(−1 − μ)², its gradient 2 (...)
      for (int64_t j = 0; j < A; ++j) {
        const float up = std::max(m[j] - 1.0f, 0.0f), down = std::max(-1.0f - m[j], 0.0f);
        s.bl += static_cast<double>(up) * up + static_cast<double>(down) * down;
        gm[i * A + j] += bound * 2.0f * (up - down);
      }
    }
    float vp = v[i];
    bool passes = true;
    if (cvf > 0.0f) {
      const float d = v[i] - ov[i];
      passes = d >= -cvf && d <= cvf;
      vp = ov[i] + std::min(std::max(d, -cvf), cvf);
    }
    const float e = ret[i] - vp;
    s.vl += static_cast<double>(e) * e;
    gv[i] = passes ? static_cast<float>(vl_scale * e) : 0.0f;
  }
  s.el = -entropy * static_cast<double>(B);
  float* gl = g_log_std.data_ptr<float>();
  for (int64_t j = 0; j < A; ++j)
    gl[j] = static_cast<float>(g_ls[j] - c.ent_coef * static_cast<double>(B) / divisor);
  return s;
}

std::pair<double, double> mean_std(const torch::Tensor& x) {
  const float* p = x.data_ptr<float>();
  const int64_t n = x.numel();
  double m = 0;
  for (int64_t i = 0; i < n; ++i) m += p[i];
  m /= static_cast<double>(n);
  double v = 0;
  for (int64_t i = 0; i < n; ++i) v += (p[i] - m) * (p[i] - m);
  return {m, n > 1 ? std::sqrt(v / static_cast<double>(n - 1)) : 0.0};
}

CapsTargets caps_targets(nn::ActorCriticImpl& model, const RolloutTensors& mb, const PpoConfig& c) {
  torch::NoGradGuard ng;
  CapsTargets t;
  if (c.caps_temporal > 0.0) {
    if (!mb.next_obs.defined())
      throw Error("ppo.caps_temporal needs the rollout's next observations (none in this data)");
    t.next_mean = model.action_mean(mb.next_obs, mb.next_lam);
    const double valid = mb.next_valid.sum().item<double>();
    t.next_weight = valid > 0.0 ? mb.next_valid / valid : torch::zeros_like(mb.next_valid);
  }
  if (c.caps_spatial > 0.0)  // the global generator: seeded by the run, saved in checkpoints
    t.pert_mean = model.action_mean(mb.obs + c.caps_sigma * torch::randn(mb.obs.sizes()), mb.lam);
  return t;
}

torch::Tensor caps_gradient(const torch::Tensor& mean, const CapsTargets& t, const PpoConfig& c) {
  torch::Tensor g = torch::zeros_like(mean);
  const auto unit = [&](const torch::Tensor& target) {
    return (mean - target) / caps_distance(mean, target).unsqueeze(1);
  };
  if (t.next_mean.defined())
    g = g + c.caps_temporal * t.next_weight.unsqueeze(1) * unit(t.next_mean);
  if (t.pert_mean.defined())
    g = g + (c.caps_spatial / static_cast<double>(mean.size(0))) * unit(t.pert_mean);
  return g;
}

torch::Tensor caps_loss(const torch::Tensor& mean, const CapsTargets& t, const PpoConfig& c) {
  torch::Tensor l = torch::zeros({}, mean.options());
  if (t.next_mean.defined())
    l = l + c.caps_temporal * (t.next_weight * caps_distance(mean, t.next_mean)).sum();
  if (t.pert_mean.defined()) l = l + c.caps_spatial * caps_distance(mean, t.pert_mean).mean();
  return l;
}

}  // namespace hyperrl::rl
