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

LossTerms ppo_loss(const nn::Evaluation& ev, const RolloutTensors& mb, const LossOptions& opt,
                   const AdvantageStats* world) {
  LossTerms t;
  const torch::Tensor values = ev.value.flatten();
  // Normalise the advantages over this minibatch (unbiased std, as torch's default).
  torch::Tensor adv = mb.advantages;
  if (world && opt.normalize_advantage)
    adv = (adv - world->mean) / (world->std + 1e-8);
  else if (opt.normalize_advantage && adv.numel() > 1)
    adv = (adv - adv.mean()) / (adv.std() + 1e-8);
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

struct PpoLearner::Impl {
  std::shared_ptr<nn::ActorCriticImpl> model;
  PpoConfig cfg;
  std::vector<torch::Tensor> params;
  std::unique_ptr<torch::optim::Adam> adam;
  std::shared_ptr<World> world;  // never null: one process is a world of one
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
  // One minibatch's loss terms as this rank's share of the world's means.
  struct Terms {
    double pg = 0, vl = 0, el = 0, kl = 0, clipped = 0, loss = 0;
  };
  bool step(const RolloutTensors& mb, double M, const AdvantageStats& adv, Terms* out);
  void sum_gradients();
};

PpoLearner::PpoLearner(std::shared_ptr<nn::ActorCriticImpl> model, const PpoConfig& cfg,
                       std::shared_ptr<World> world, RowShare share, int threads)
    : impl_(std::make_unique<Impl>()) {
  if (threads < 1)
    throw Error("ppo: the update needs at least one thread, got " + std::to_string(threads));
  impl_->model = std::move(model);
  impl_->cfg = cfg;
  impl_->world = world ? std::move(world) : std::make_shared<World>();
  impl_->share = share;
  if ((cfg.caps_temporal > 0.0 || cfg.caps_spatial > 0.0) && impl_->world->size() > 1)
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

// One minibatch's step, the same in one process and in a world (a process is a world of one whose
// collectives do nothing): this rank's samples `mb` (possibly none) of a minibatch of M samples
// whose advantages are normalised with `adv`. Its loss terms come back as this rank's share of the
// world's means (one process: the minibatch's means) into `out`. Every rank calls it for every
// minibatch: one all-reduce of the gradients, one more for the KL stop (the world's KL decides
// before the step). Returns false, with no step taken, when the KL stop fires.
bool PpoLearner::Impl::step(const RolloutTensors& mb, double M, const AdvantageStats& adv,
                            Terms* out) {
  const PpoConfig& c = cfg;
  const int64_t B = mb.obs.defined() ? mb.size() : 0;
  const double share = static_cast<double>(B) / M;  // 1 in one process
  const bool normalize = c.normalize_advantage && M > 1.0;
  Terms t;
  torch::Tensor loss;  // autograd's
  if (B > 0) {
    const CapsTargets caps = caps_targets(*model, mb, c);  // before the fused forward
    if (fused) {
      fused->forward(mb.obs, mb.lam);
      const auto [am, as] = !normalize ? std::pair<double, double>{0, 0}
                            : adv.own  ? mean_std(mb.advantages)
                                       : std::pair<double, double>{adv.mean, adv.std};
      const LossSums s = fused_loss(fused->mean(), fused->value(), model->log_std, mb, c, normalize,
                                    am, as, M, g_mean, g_value, g_log_std);
      t = {s.pg / M,      s.vl / M,
           s.el / M,      s.kl / M,
           s.clipped / M, (s.pg + c.ent_coef * s.el + c.vf_coef * s.vl + c.bound_coef * s.bl) / M};
      if (caps.any()) {  // its gradient in μ, added to the surrogate's (the neighbours are fixed)
        g_mean.add_(caps_gradient(fused->mean(), caps, c));
        t.loss += caps_loss(fused->mean(), caps, c).item<double>();
      }
    } else {
      LossOptions opt;
      opt.clip_range = c.clip_range;
      opt.clip_range_vf = c.clip_range_vf;
      opt.ent_coef = c.ent_coef;
      opt.vf_coef = c.vf_coef;
      opt.bound_coef = c.bound_coef;
      opt.normalize_advantage = normalize;
      const nn::Evaluation ev = model->evaluate(mb.obs, mb.lam, mb.actions);
      LossTerms lt = ppo_loss(ev, mb, opt, adv.own ? nullptr : &adv);
      if (caps.any()) lt.loss = lt.loss + caps_loss(ev.mean, caps, c);
      loss = share == 1.0 ? lt.loss : lt.loss * share;
      t = {lt.policy_loss.item<double>() * share,   lt.value_loss.item<double>() * share,
           lt.entropy_loss.item<double>() * share,  lt.approx_kl.item<double>() * share,
           lt.clip_fraction.item<double>() * share, loss.item<double>()};
    }
  }
  *out = t;
  if (c.target_kl > 0.0 && world->sum(t.kl, "the KL all-reduce") > 1.5 * c.target_kl) return false;
  if (B > 0 && fused) {
    fused->backward(g_mean, g_value, g_log_std);  // overwrites every .grad
  } else {
    zero_grads();
    if (B > 0) loss.backward();
  }
  if (!world->single()) sum_gradients();
  clip_and_step(c.max_grad_norm);
  return true;
}

// The gradients summed over the world in one all-reduce.
void PpoLearner::Impl::sum_gradients() {
  torch::NoGradGuard ng;
  if (flat) {
    world->allreduce_sum(flat->grad, "the gradient all-reduce");
    return;
  }
  std::vector<torch::Tensor> parts;
  for (torch::Tensor& p : params) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    parts.push_back(p.grad().reshape({-1}));
  }
  torch::Tensor all = torch::cat(parts);
  world->allreduce_sum(all, "the gradient all-reduce");
  int64_t off = 0;
  for (torch::Tensor& p : params) {
    const int64_t k = p.numel();
    p.grad().copy_(all.narrow(0, off, k).view_as(p));
    off += k;
  }
}

UpdateStats PpoLearner::update(const RolloutTensors& data, double progress_remaining,
                               const Permutation& permute) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const PpoConfig& c = m.cfg;
  World& world = *m.world;
  UpdateStats s;
  s.learning_rate = learning_rate(c, progress_remaining);
  set_learning_rate(s.learning_rate);
  m.model->train();
  const double world_s0 = world.collective_seconds();
  // the world's T · share.total samples, this rank's being rows [share.base, share.base +
  // share.rows) of every step (one process: all of them)
  const RowShare share = world.single() ? RowShare{0, data.size(), data.size()} : m.share;
  if (share.rows <= 0 || data.size() % share.rows != 0)
    throw Error("ppo: " + std::to_string(data.size()) + " samples are not whole steps of " +
                std::to_string(share.rows) + " rows");
  const int64_t n = data.size() / share.rows * share.total;
  std::vector<int64_t> local_of(static_cast<size_t>(n)), local;
  // Σ over minibatches of the terms (the last epoch's for the KL), and the last minibatch's loss:
  // this rank's shares, summed over the world once at the end
  double sums[5] = {0, 0, 0, 0, 0};  // pg, vl, el, clip fraction, KL
  int64_t count = 0, kl_count = 0;
  bool keep_going = true;
  for (int epoch = 0; epoch < c.n_epochs && keep_going; ++epoch) {
    const std::vector<int64_t> perm = permute(n);
    if (static_cast<int64_t>(perm.size()) != n)
      throw Error("ppo: the permutation has " + std::to_string(perm.size()) +
                  " entries, expected " + std::to_string(n));
    // where each of the epoch's samples sits in this rank's data (−1: another rank's), and, in a
    // world, the advantages' Σ A and Σ A² of every minibatch of the epoch (they do not change
    // during the update), summed over the ranks in one all-reduce; one process normalises each
    // minibatch with its own statistics, as SB3
    const int64_t K = (n + c.batch_size - 1) / c.batch_size;
    torch::Tensor adv_sums = torch::zeros({K, 2}, torch::kFloat64);
    double* as = adv_sums.data_ptr<double>();
    const float* a = data.advantages.data_ptr<float>();
    for (int64_t k = 0; k < n; ++k) {
      const int64_t g = perm[static_cast<size_t>(k)];
      const int64_t row = g % share.total - share.base;
      const bool mine = row >= 0 && row < share.rows;
      const int64_t i = mine ? g / share.total * share.rows + row : -1;
      local_of[static_cast<size_t>(k)] = i;
      if (mine && !world.single()) {
        as[2 * (k / c.batch_size)] += a[i];
        as[2 * (k / c.batch_size) + 1] += static_cast<double>(a[i]) * a[i];
      }
    }
    if (!world.single()) world.allreduce_sum(adv_sums, "the advantage statistics all-reduce");
    sums[4] = 0;
    kl_count = 0;
    for (int64_t start = 0; start < n; start += c.batch_size) {
      const int64_t len = std::min<int64_t>(c.batch_size, n - start);
      local.clear();
      for (int64_t k = start; k < start + len; ++k)
        if (local_of[static_cast<size_t>(k)] >= 0)
          local.push_back(local_of[static_cast<size_t>(k)]);
      RolloutTensors mb;
      if (!local.empty())
        mb = data.index(
            torch::from_blob(local.data(), {static_cast<int64_t>(local.size())}, torch::kInt64));
      AdvantageStats adv;  // one process: the minibatch's own
      if (!world.single()) {
        const double M = static_cast<double>(len), sa = as[2 * (start / c.batch_size)];
        adv.own = false;
        adv.mean = sa / M;
        adv.std = std::sqrt(std::max(
            0.0, (as[2 * (start / c.batch_size) + 1] - sa * adv.mean) / std::max(M - 1.0, 1.0)));
      }
      Impl::Terms t;
      const bool stepped = m.step(mb, static_cast<double>(len), adv, &t);
      sums[0] += t.pg;
      sums[1] += t.vl;
      sums[2] += t.el;
      sums[3] += t.clipped;
      sums[4] += t.kl;
      ++count;
      ++kl_count;
      s.loss = t.loss;
      if (!stepped) {
        keep_going = false;
        s.early_stopped = true;
        break;
      }
      ++s.minibatch_steps;
    }
    ++n_updates_;
    ++s.epochs;
  }
  if (!world.single()) {
    torch::Tensor w =
        torch::tensor({sums[0], sums[1], sums[2], sums[3], sums[4], s.loss}, torch::kFloat64);
    world.allreduce_sum(w, "the loss all-reduce");
    for (int j = 0; j < 5; ++j) sums[j] = w[j].item<double>();
    s.loss = w[5].item<double>();
  }
  if (count > 0) {
    s.policy_gradient_loss = sums[0] / count;
    s.value_loss = sums[1] / count;
    s.entropy_loss = sums[2] / count;
    s.clip_fraction = sums[3] / count;
  }
  s.approx_kl = kl_count ? sums[4] / static_cast<double>(kl_count) : 0.0;
  {
    torch::NoGradGuard ng;
    s.std = torch::exp(m.model->log_std).mean().item<double>();
  }
  s.n_updates = n_updates_;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.world_seconds = world.collective_seconds() - world_s0;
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
