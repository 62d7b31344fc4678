// Internal to src/rl: Adam and the gradient-norm clip over one flat buffer (the fused update's).
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "hyperrl/core/thread_pool.h"

namespace hyperrl::rl {

// torch.optim.Adam (no weight decay, no amsgrad) and clip_grad_norm_ over parameters whose data
// and gradients are views into one buffer each: one pass instead of a handful of ops per tensor.
// The same float arithmetic per entry as torch's Adam: m = β1 m + (1 − β1) g, v = β2 v + (1 − β2)
// g², p −= lr / (1 − β1^t) · m / (√v / √(1 − β2^t) + ε). The clip's total norm is one norm of the
// whole buffer (torch: the norm of the per-tensor norms; equal up to float rounding).
struct FlatAdam {
  std::vector<torch::Tensor> params;
  torch::Tensor data, grad, exp_avg, exp_avg_sq;  // [N]
  int64_t steps = 0;
  double lr = 1e-3, eps = 1e-8;
  static constexpr double kBeta1 = 0.9,
                          kBeta2 = 0.999;  // torch's defaults, as the Adam it replaces

  FlatAdam(std::vector<torch::Tensor> ps, double lr_, double eps_)
      : params(std::move(ps)), lr(lr_), eps(eps_) {
    torch::NoGradGuard ng;
    int64_t n = 0;
    for (const auto& p : params) n += p.numel();
    data = torch::empty({n});
    grad = torch::zeros({n});
    exp_avg = torch::zeros({n});
    exp_avg_sq = torch::zeros({n});
    int64_t off = 0;
    for (auto& p : params) {
      const int64_t k = p.numel();
      data.narrow(0, off, k).copy_(p.detach().reshape({-1}));
      p.set_data(data.narrow(0, off, k).view(p.sizes()));
      p.mutable_grad() = grad.narrow(0, off, k).view(p.sizes());
      off += k;
    }
  }

  double clip(double max_norm) {
    torch::NoGradGuard ng;
    const double total = grad.norm().item<double>();
    const double coef = max_norm / (total + 1e-6);
    if (coef < 1.0) grad.mul_(static_cast<float>(coef));
    return total;
  }

  // Entry by entry, so `pool` (null: this thread) may split the entries without changing a bit.
  void step(ThreadPool* pool) {
    ++steps;
    const double bc1 = 1.0 - std::pow(kBeta1, static_cast<double>(steps));
    const double bc2 = 1.0 - std::pow(kBeta2, static_cast<double>(steps));
    const float b1 = static_cast<float>(kBeta1), b2 = static_cast<float>(kBeta2);
    const float c1 = static_cast<float>(1.0 - kBeta1), c2 = static_cast<float>(1.0 - kBeta2);
    const float sq = static_cast<float>(std::sqrt(bc2)), e = static_cast<float>(eps);
    const float step_size = static_cast<float>(lr / bc1);
    float* p = data.data_ptr<float>();
    const float* g = grad.data_ptr<float>();
    float* m = exp_avg.data_ptr<float>();
    float* v = exp_avg_sq.data_ptr<float>();
    const auto body = [=](int, size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        m[i] = m[i] * b1 + c1 * g[i];
        v[i] = v[i] * b2 + c2 * (g[i] * g[i]);
        p[i] = p[i] - step_size * (m[i] / (std::sqrt(v[i]) / sq + e));
      }
    };
    const size_t n = static_cast<size_t>(data.numel());
    if (pool)
      pool->parallel_for(n, body, 16);
    else
      body(0, 0, n);
  }

  // The state into / out of torch's Adam (the checkpoint format: per-parameter step, exp_avg and
  // exp_avg_sq).
  void to_torch(torch::optim::Adam& adam) const {
    adam.state().clear();
    if (steps == 0) return;
    int64_t off = 0;
    for (const auto& p : params) {
      const int64_t k = p.numel();
      auto st = std::make_unique<torch::optim::AdamParamState>();
      st->step(steps);
      st->exp_avg(exp_avg.narrow(0, off, k).view(p.sizes()).clone());
      st->exp_avg_sq(exp_avg_sq.narrow(0, off, k).view(p.sizes()).clone());
      adam.state()[c10::guts::to_string(p.unsafeGetTensorImpl())] = std::move(st);
      off += k;
    }
  }
  void from_torch(torch::optim::Adam& adam) {
    torch::NoGradGuard ng;
    exp_avg.zero_();
    exp_avg_sq.zero_();
    steps = 0;
    int64_t off = 0;
    for (const auto& p : params) {
      const int64_t k = p.numel();
      const auto it = adam.state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
      if (it != adam.state().end()) {
        auto& st = static_cast<torch::optim::AdamParamState&>(*it->second);
        exp_avg.narrow(0, off, k).copy_(st.exp_avg().reshape({-1}));
        exp_avg_sq.narrow(0, off, k).copy_(st.exp_avg_sq().reshape({-1}));
        steps = st.step();
      }
      off += k;
    }
  }
};

}  // namespace hyperrl::rl
