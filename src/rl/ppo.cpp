// SB3 PPO.train in LibTorch: losses, gradient clipping, Adam and the epoch/minibatch loop.
#include "hyperrl/rl/ppo.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "flat_adam.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/nn/fused.h"
#include "ppo_parts.h"

namespace hyperrl::rl {

RolloutTensors RolloutTensors::index(const torch::Tensor& idx) const {
  RolloutTensors r;
  r.obs = obs.index_select(0, idx);
  if (lam.defined()) r.lam = lam.index_select(0, idx);
  r.actions = actions.index_select(0, idx);
  r.old_log_prob = old_log_prob.index_select(0, idx);
  r.old_values = old_values.index_select(0, idx);
  r.advantages = advantages.index_select(0, idx);
  r.returns = returns.index_select(0, idx);
  if (next_obs.defined()) {
    r.next_obs = next_obs.index_select(0, idx);
    if (next_lam.defined()) r.next_lam = next_lam.index_select(0, idx);
    r.next_valid = next_valid.index_select(0, idx);
  }
  return r;
}

torch::Tensor bound_loss(const torch::Tensor& mean) {
  return (torch::relu(mean - 1.0).pow(2) + torch::relu(-1.0 - mean).pow(2)).sum(1);
}

torch::Tensor caps_distance(const torch::Tensor& mean, const torch::Tensor& target) {
  return torch::sqrt((mean - target).pow(2).sum(1) + 1e-12);
}

LossTerms ppo_loss(const nn::Evaluation& ev, const RolloutTensors& mb, const LossOptions& opt) {
  LossTerms t;
  const torch::Tensor values = ev.value.flatten();
  // Normalise the advantages over this minibatch (unbiased std, as torch's default).
  torch::Tensor adv = mb.advantages;
  if (opt.normalize_advantage && adv.numel() > 1) adv = (adv - adv.mean()) / (adv.std() + 1e-8);
  // Clipped surrogate.
  const torch::Tensor ratio = torch::exp(ev.log_prob - mb.old_log_prob);
  const torch::Tensor l1 = adv * ratio;
  const torch::Tensor l2 = adv * torch::clamp(ratio, 1 - opt.clip_range, 1 + opt.clip_range);
  t.policy_loss = -torch::min(l1, l2).mean();
  // Value loss: plain MSE to the GAE returns, optionally clipped around the rollout's values.
  torch::Tensor values_pred = values;
  if (opt.clip_range_vf > 0.0)
    values_pred =
        mb.old_values + torch::clamp(values - mb.old_values, -opt.clip_range_vf, opt.clip_range_vf);
  t.value_loss = torch::mse_loss(mb.returns, values_pred);
  // Entropy bonus.
  t.entropy_loss = -torch::mean(ev.entropy);
  t.loss = t.policy_loss + opt.ent_coef * t.entropy_loss + opt.vf_coef * t.value_loss;
  if (opt.bound_coef > 0.0) t.loss = t.loss + opt.bound_coef * bound_loss(ev.mean).mean();
  // Diagnostics without a graph.
  {
    torch::NoGradGuard ng;
    t.clip_fraction = torch::mean((torch::abs(ratio - 1) > opt.clip_range).to(torch::kFloat));
    const torch::Tensor log_ratio = ev.log_prob - mb.old_log_prob;
    t.approx_kl = torch::mean((torch::exp(log_ratio) - 1) - log_ratio);
  }
  return t;
}

double clip_grad_norm(const std::vector<torch::Tensor>& params, double max_norm) {
  std::vector<torch::Tensor> grads;
  for (const auto& p : params)
    if (p.grad().defined()) grads.push_back(p.grad());
  if (grads.empty()) return 0.0;
  torch::NoGradGuard ng;
  // total = norm(stack([norm(g) for g])), as the Python implementation (even for one tensor).
  std::vector<torch::Tensor> norms;
  norms.reserve(grads.size());
  for (const auto& g : grads) norms.push_back(torch::norm(g.detach(), 2.0));
  const torch::Tensor total = torch::norm(torch::stack(norms), 2.0);
  const torch::Tensor coef = max_norm / (total + 1e-6);
  const torch::Tensor coef_clamped = torch::clamp(coef, c10::nullopt, 1.0);
  for (auto& g : grads) g.detach().mul_(coef_clamped);
  return total.item<double>();
}

double learning_rate(const PpoConfig& cfg, double progress_remaining) {
  if (cfg.lr_schedule == "linear") return cfg.lr * progress_remaining;
  return cfg.lr;
}

std::vector<int64_t> random_permutation(int64_t n, Rng& rng) {
  std::vector<int64_t> p(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) p[i] = i;
  for (int64_t i = n - 1; i > 0; --i) {
    const int64_t j = static_cast<int64_t>(rng.below(static_cast<uint64_t>(i + 1)));
    std::swap(p[i], p[j]);
  }
  return p;
}


namespace {
torch::Tensor scalar(double x) { return torch::scalar_tensor(x, torch::kFloat64); }
}  // namespace

struct PpoLearner::Impl {
  std::shared_ptr<nn::ActorCriticImpl> model;
  PpoConfig cfg;
  std::vector<torch::Tensor> params;
  std::unique_ptr<torch::optim::Adam> adam;
  std::shared_ptr<World> world;  // null or single: one process
  RowShare share;
  std::unique_ptr<ThreadPool> pool;  // the update's threads beyond this one (null: one thread)
  std::unique_ptr<nn::FusedActorCritic> fused;  // null: autograd
  torch::Tensor g_mean, g_value, g_log_std;     // the fused loss's output gradients
  // With the fused pass, every parameter and its .grad are views into one buffer each, and Adam and
  // the norm clip run on those (FlatAdam); the torch Adam only (de)serialises their state.
  std::unique_ptr<FlatAdam> flat;
  void zero_grads() {
    if (flat)
      flat->grad.zero_();
    else
      adam->zero_grad();
  }
  void clip_and_step(double max_grad_norm) {
    if (flat) {
      flat->clip(max_grad_norm);
      flat->step(pool.get());
    } else {
      clip_grad_norm(params, max_grad_norm);
      adam->step();
    }
  }
  bool distributed() const { return world && !world->single(); }
};

PpoLearner::PpoLearner(std::shared_ptr<nn::ActorCriticImpl> model, const PpoConfig& cfg,
                       std::shared_ptr<World> world, RowShare share, int threads)
    : impl_(std::make_unique<Impl>()) {
  if (threads < 1)
    throw Error("ppo: the update needs at least one thread, got " + std::to_string(threads));
  impl_->model = std::move(model);
  impl_->cfg = cfg;
  impl_->world = std::move(world);
  impl_->share = share;
  if ((cfg.caps_temporal > 0.0 || cfg.caps_spatial > 0.0) && impl_->world &&
      impl_->world->size() > 1)
    throw Error("ppo.caps_temporal / ppo.caps_spatial: CAPS runs in one process only, not with " +
                std::to_string(impl_->world->size()) + " data-parallel ranks");
  impl_->params = impl_->model->parameters();
  impl_->adam = std::make_unique<torch::optim::Adam>(
      impl_->params, torch::optim::AdamOptions(cfg.lr).eps(cfg.adam_eps));
  if (cfg.fused_update && nn::fused_unsupported_reason(*impl_->model).empty()) {
    impl_->flat = std::make_unique<FlatAdam>(impl_->params, cfg.lr, cfg.adam_eps);
    if (threads > 1) impl_->pool = std::make_unique<ThreadPool>(threads);
    impl_->fused = std::make_unique<nn::FusedActorCritic>(*impl_->model, impl_->pool.get());
    if (impl_->fused->threads() == 1) impl_->pool.reset();  // no BLAS two threads may share
  }
}

bool PpoLearner::fused() const { return impl_->fused != nullptr; }
nn::FusedActorCritic* PpoLearner::fused_pass() const { return impl_->fused.get(); }
int PpoLearner::threads() const { return impl_->fused ? impl_->fused->threads() : 1; }

PpoLearner::~PpoLearner() = default;

void PpoLearner::set_learning_rate(double lr) {
  for (auto& group : impl_->adam->param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  if (impl_->flat) impl_->flat->lr = lr;
}

bool PpoLearner::minibatch_step(const RolloutTensors& mb, LossTerms* terms) {
  const PpoConfig& c = impl_->cfg;
  if (impl_->fused) {
    nn::FusedActorCritic& f = *impl_->fused;
    const CapsTargets caps = caps_targets(*impl_->model, mb, c);  // before f's forward
    f.forward(mb.obs, mb.lam);
    const int64_t B = mb.size();
    const bool normalize = c.normalize_advantage && B > 1;
    const auto [am, as] = normalize ? mean_std(mb.advantages) : std::pair<double, double>{0, 0};
    const LossSums s =
        fused_loss(f.mean(), f.value(), impl_->model->log_std, mb, c, normalize, am, as,
                   static_cast<double>(B), impl_->g_mean, impl_->g_value, impl_->g_log_std);
    const double n = static_cast<double>(B);
    terms->policy_loss = scalar(s.pg / n);
    terms->value_loss = scalar(s.vl / n);
    terms->entropy_loss = scalar(s.el / n);
    terms->loss = scalar((s.pg + c.ent_coef * s.el + c.vf_coef * s.vl + c.bound_coef * s.bl) / n);
    if (caps.any()) {  // its gradient in μ, added to the surrogate's (the neighbours are fixed)
      impl_->g_mean.add_(caps_gradient(f.mean(), caps, c));
      terms->loss = terms->loss + caps_loss(f.mean(), caps, c).to(torch::kFloat64);
    }
    terms->approx_kl = scalar(s.kl / n);
    terms->clip_fraction = scalar(s.clipped / n);
    if (c.target_kl > 0.0 && s.kl / n > 1.5 * c.target_kl) return false;
    f.backward(impl_->g_mean, impl_->g_value, impl_->g_log_std);
    impl_->clip_and_step(c.max_grad_norm);
    return true;
  }
  LossOptions opt;
  opt.clip_range = c.clip_range;
  opt.clip_range_vf = c.clip_range_vf;
  opt.ent_coef = c.ent_coef;
  opt.vf_coef = c.vf_coef;
  opt.bound_coef = c.bound_coef;
  opt.normalize_advantage = c.normalize_advantage;
  const CapsTargets caps = caps_targets(*impl_->model, mb, c);
  const nn::Evaluation ev = impl_->model->evaluate(mb.obs, mb.lam, mb.actions);
  *terms = ppo_loss(ev, mb, opt);
  if (caps.any()) terms->loss = terms->loss + caps_loss(ev.mean, caps, c);
  // Target-KL stop: checked on this minibatch before its step (SB3 ≥ 1.0).
  if (c.target_kl > 0.0 && terms->approx_kl.item<double>() > 1.5 * c.target_kl) return false;
  impl_->adam->zero_grad();
  terms->loss.backward();
  clip_grad_norm(impl_->params, c.max_grad_norm);
  impl_->adam->step();
  return true;
}

bool PpoLearner::world_minibatch_step(const RolloutTensors& data, const std::vector<int64_t>& local,
                                      int64_t world_size, const double adv_sums[2],
                                      LossTerms* terms) {
  const PpoConfig& c = impl_->cfg;
  World& world = *impl_->world;
  const double M = static_cast<double>(world_size);
  const bool mine = !local.empty();
  const bool kl_stop = c.target_kl > 0.0;
  RolloutTensors mb;
  nn::Evaluation ev;
  torch::Tensor ratio;
  // This rank's Σ KL term and Σ clipped, in float64 (the world's: summed over the ranks).
  auto diag = torch::zeros({2}, torch::kFloat64);
  const bool fused = impl_->fused != nullptr;
  const bool normalize = c.normalize_advantage && world_size > 1;
  const double adv_mean = adv_sums[0] / M;
  const double adv_std =
      std::sqrt(std::max(0.0, (adv_sums[1] - adv_sums[0] * adv_mean) / std::max(M - 1.0, 1.0)));
  LossSums sums;
  if (mine) {
    const torch::Tensor idx = torch::from_blob(const_cast<int64_t*>(local.data()),
                                               {static_cast<int64_t>(local.size())}, torch::kInt64);
    mb = data.index(idx);
  }
  if (mine && fused) {
    impl_->fused->forward(mb.obs, mb.lam);
    sums = fused_loss(impl_->fused->mean(), impl_->fused->value(), impl_->model->log_std, mb, c,
                      normalize, adv_mean, adv_std, M, impl_->g_mean, impl_->g_value,
                      impl_->g_log_std);
    diag[0] = sums.kl;
    diag[1] = sums.clipped;
  } else if (mine) {
    ev = impl_->model->evaluate(mb.obs, mb.lam, mb.actions);
    ratio = torch::exp(ev.log_prob - mb.old_log_prob);
    torch::NoGradGuard ng;
    const torch::Tensor log_ratio = ev.log_prob - mb.old_log_prob;
    diag[0] = ((torch::exp(log_ratio) - 1) - log_ratio).to(torch::kFloat64).sum();
    diag[1] = (torch::abs(ratio - 1) > c.clip_range).to(torch::kFloat64).sum();
  }
  // The KL stop decides before the step, so it needs the world's KL first: one more collective.
  bool step = true;
  if (kl_stop) {
    world.allreduce_sum(diag, "the KL all-reduce");
    step = !(diag[0].item<double>() / M > 1.5 * c.target_kl);
  }
  // This rank's share of the world's mean losses: its samples' sums over the world's count.
  torch::Tensor pg = torch::zeros({}), vl = torch::zeros({}), el = torch::zeros({}),
                bl = torch::zeros({});
  if (mine && fused) {
    pg = torch::scalar_tensor(sums.pg);
    vl = torch::scalar_tensor(sums.vl);
    el = torch::scalar_tensor(sums.el);
    bl = torch::scalar_tensor(sums.bl);
  } else if (mine) {
    torch::Tensor adv = mb.advantages;
    if (normalize) adv = (adv - adv_mean) / (adv_std + 1e-8);
    pg = -torch::min(adv * ratio, adv * torch::clamp(ratio, 1 - c.clip_range, 1 + c.clip_range))
              .sum();
    const torch::Tensor values = ev.value.flatten();
    torch::Tensor values_pred = values;
    if (c.clip_range_vf > 0.0)
      values_pred =
          mb.old_values + torch::clamp(values - mb.old_values, -c.clip_range_vf, c.clip_range_vf);
    vl = (mb.returns - values_pred).pow(2).sum();
    el = -ev.entropy.sum();
    if (c.bound_coef > 0.0) bl = bound_loss(ev.mean).sum();
  }
  // The gradients (when stepping), the loss sums and (without the KL stop) the diagnostics,
  // summed over the world in one all-reduce.
  std::vector<torch::Tensor> parts;
  if (step) {
    if (fused && mine) {
      impl_->fused->backward(impl_->g_mean, impl_->g_value, impl_->g_log_std);
    } else {
      impl_->zero_grads();
      if (mine) ((pg + c.ent_coef * el + c.vf_coef * vl + c.bound_coef * bl) / M).backward();
    }
    if (impl_->flat) {
      parts.push_back(impl_->flat->grad);
    } else {
      for (torch::Tensor& p : impl_->params) {
        if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
        parts.push_back(p.grad().reshape({-1}));
      }
    }
  }
  parts.push_back(torch::stack({pg.detach(), vl.detach(), el.detach()}).to(torch::kFloat32));
  if (!kl_stop) parts.push_back(diag.to(torch::kFloat32));
  torch::Tensor flat = torch::cat(parts);
  world.allreduce_sum(flat, step ? "the gradient all-reduce" : "the loss all-reduce");
  const int64_t tail = flat.numel() - (kl_stop ? 3 : 5);
  terms->policy_loss = flat[tail] / M;
  terms->value_loss = flat[tail + 1] / M;
  terms->entropy_loss = flat[tail + 2] / M;
  terms->loss =
      terms->policy_loss + c.ent_coef * terms->entropy_loss + c.vf_coef * terms->value_loss;
  const torch::Tensor world_diag = kl_stop ? diag : flat.narrow(0, tail + 3, 2).to(torch::kFloat64);
  terms->approx_kl = world_diag[0] / M;
  terms->clip_fraction = world_diag[1] / M;
  if (!step) return false;
  {
    torch::NoGradGuard ng;
    if (impl_->flat) {
      impl_->flat->grad.copy_(flat.narrow(0, 0, impl_->flat->grad.numel()));
    } else {
      int64_t off = 0;
      for (torch::Tensor& p : impl_->params) {
        const int64_t k = p.numel();
        p.grad().copy_(flat.narrow(0, off, k).view_as(p));
        off += k;
      }
    }
  }
  impl_->clip_and_step(c.max_grad_norm);
  return true;
}

UpdateStats PpoLearner::update(const RolloutTensors& data, double progress_remaining,
                               const Permutation& permute) {
  const auto t0 = std::chrono::steady_clock::now();
  const PpoConfig& c = impl_->cfg;
  UpdateStats s;
  s.learning_rate = learning_rate(c, progress_remaining);
  set_learning_rate(s.learning_rate);
  impl_->model->train();
  const bool dist = impl_->distributed();
  const double world_s0 = dist ? impl_->world->collective_seconds() : 0.0;
  const RowShare& share = impl_->share;
  // one process: the rollout's samples; a world: the world's T · share.total, this rank's rows
  // being [share.base, share.base + share.rows) of every step
  if (dist && (share.rows <= 0 || data.size() % share.rows != 0))
    throw Error("ppo: " + std::to_string(data.size()) + " samples are not whole steps of " +
                std::to_string(share.rows) + " rows");
  const int64_t n = dist ? data.size() / share.rows * share.total : data.size();
  std::vector<int64_t> local, local_of;
  double pg = 0, vl = 0, el = 0, cf = 0;
  int64_t count = 0;
  bool keep_going = true;
  for (int epoch = 0; epoch < c.n_epochs && keep_going; ++epoch) {
    const std::vector<int64_t> perm = permute(n);
    if (static_cast<int64_t>(perm.size()) != n)
      throw Error("ppo: the permutation has " + std::to_string(perm.size()) +
                  " entries, expected " + std::to_string(n));
    const torch::Tensor idx_all =
        torch::from_blob(const_cast<int64_t*>(perm.data()), {n}, torch::kInt64);
    // A world: where each of the epoch's samples sits in this rank's data (−1: another rank's),
    // and the advantages' Σ A and Σ A² of every minibatch of the epoch (they do not change during
    // the update), summed over the ranks in one all-reduce.
    torch::Tensor adv_sums;
    if (dist) {
      local_of.assign(static_cast<size_t>(n), -1);
      const int64_t K = (n + c.batch_size - 1) / c.batch_size;
      adv_sums = torch::zeros({K, 2}, torch::kFloat64);
      double* as = adv_sums.data_ptr<double>();
      const float* adv = data.advantages.data_ptr<float>();
      for (int64_t k = 0; k < n; ++k) {
        const int64_t g = perm[static_cast<size_t>(k)];
        const int64_t row = g % share.total - share.base;
        if (row < 0 || row >= share.rows) continue;
        const int64_t i = g / share.total * share.rows + row;
        local_of[static_cast<size_t>(k)] = i;
        as[2 * (k / c.batch_size)] += adv[i];
        as[2 * (k / c.batch_size) + 1] += static_cast<double>(adv[i]) * adv[i];
      }
      impl_->world->allreduce_sum(adv_sums, "the advantage statistics all-reduce");
    }
    double kl_sum = 0;
    int64_t kl_count = 0;
    for (int64_t start = 0; start < n; start += c.batch_size) {
      const int64_t len = std::min<int64_t>(c.batch_size, n - start);
      LossTerms t;
      bool stepped = false;
      if (dist) {
        local.clear();
        for (int64_t k = start; k < start + len; ++k)
          if (local_of[static_cast<size_t>(k)] >= 0)
            local.push_back(local_of[static_cast<size_t>(k)]);
        stepped = world_minibatch_step(
            data, local, len, adv_sums.data_ptr<double>() + 2 * (start / c.batch_size), &t);
      } else {
        stepped = minibatch_step(data.index(idx_all.narrow(0, start, len)), &t);
      }
      pg += t.policy_loss.item<double>();
      vl += t.value_loss.item<double>();
      el += t.entropy_loss.item<double>();
      cf += t.clip_fraction.item<double>();
      ++count;
      kl_sum += t.approx_kl.item<double>();
      ++kl_count;
      s.loss = t.loss.item<double>();
      if (!stepped) {
        keep_going = false;
        s.early_stopped = true;
        break;
      }
      ++s.minibatch_steps;
    }
    ++n_updates_;
    ++s.epochs;
    s.approx_kl = kl_count ? kl_sum / static_cast<double>(kl_count) : 0.0;
  }
  if (count > 0) {
    s.policy_gradient_loss = pg / count;
    s.value_loss = vl / count;
    s.entropy_loss = el / count;
    s.clip_fraction = cf / count;
  }
  {
    torch::NoGradGuard ng;
    s.std = torch::exp(impl_->model->log_std).mean().item<double>();
  }
  s.n_updates = n_updates_;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (dist) s.world_seconds = impl_->world->collective_seconds() - world_s0;
  return s;
}

std::string PpoLearner::save_optimizer() const {
  if (impl_->flat) impl_->flat->to_torch(*impl_->adam);
  torch::serialize::OutputArchive ar;
  impl_->adam->save(ar);
  std::ostringstream os;
  ar.save_to(os);
  return os.str();
}

void PpoLearner::load_optimizer(const std::string& bytes) {
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(bytes.data(), bytes.size());
    impl_->adam->load(ar);
  } catch (const c10::Error& e) {
    throw CheckpointError(std::string("optimizer state is unreadable: ") +
                          e.what_without_backtrace());
  }
  if (impl_->flat) impl_->flat->from_torch(*impl_->adam);
}

}  // namespace hyperrl::rl
