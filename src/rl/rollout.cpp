// Rollout storage and collection; the order of every float operation and random draw is SB3's.
#include "hyperrl/rl/rollout.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>

#include "hyperrl/nn/fused.h"
#include "hyperrl/rl/gae.h"

namespace hyperrl::rl {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
constexpr int64_t kEvalChunk = 8192;  // rows per batched evaluation pass
}  // namespace

RolloutBuffer::RolloutBuffer(int64_t steps, const env::VecEnv& env)
    : T(steps), N(env.num_envs()), od(env.obs_dim()), ld(env.lam_dim()), ad(env.act_dim()) {
  obs = torch::zeros({T + 1, N, od});
  if (ld > 0) lam = torch::zeros({T + 1, N, ld});
  actions = torch::zeros({T, N, ad});
  rewards = torch::zeros({T, N});
  log_prob = torch::zeros({T * N});
  values = torch::zeros({T * N});
  advantages = torch::zeros({T * N});
  returns = torch::zeros({T * N});
  last_values = torch::zeros({N});
  terminated.assign(T * N, 0);
  truncated.assign(T * N, 0);
  dones.assign(T * N, 0);
  final_obs.assign(N * od, 0.f);
  final_lam.assign(N * std::max<int64_t>(ld, 1), 0.f);
}

RolloutTensors RolloutBuffer::samples(bool next_steps) {
  const int64_t S = T * N;
  RolloutTensors data;
  data.obs = obs.narrow(0, 0, T).reshape({S, od});
  if (ld > 0) data.lam = lam.narrow(0, 0, T).reshape({S, ld});
  data.actions = actions.reshape({S, ad});
  data.old_log_prob = log_prob;
  data.old_values = values;
  data.advantages = advantages;
  data.returns = returns;
  if (!next_steps) return data;
  data.next_obs = obs.narrow(0, 1, T).reshape({S, od});
  if (ld > 0) data.next_lam = lam.narrow(0, 1, T).reshape({S, ld});
  // after an episode's last step, row t + 1 holds the next episode's first observation
  data.next_valid = torch::empty({S});
  float* v = data.next_valid.data_ptr<float>();
  for (int64_t k = 0; k < S; ++k) v[k] = dones[k] ? 0.0f : 1.0f;
  return data;
}

void RolloutBuffer::carry_last() {
  obs[0].copy_(obs[T]);
  if (ld > 0) lam[0].copy_(lam[T]);
}

ActorForward::ActorForward(std::shared_ptr<nn::ActorCriticImpl> model, ThreadPool& pool)
    : model_(std::move(model)), pool_(pool), fast_(pool.size()) {}

void ActorForward::sync() {
  fast_[0].set_weights(model_->actor_snapshot());
  for (size_t w = 1; w < fast_.size(); ++w) fast_[w] = fast_[0];
}

void ActorForward::means(const float* o, const float* l, int64_t rows, float* mean, bool fast) {
  const int64_t od = model_->dims().obs, ld = model_->dims().lam, ad = model_->dims().act;
  if (fast) {
    pool_.parallel_for(static_cast<size_t>(rows), [&](int w, size_t b, size_t e) {
      if (e > b)
        fast_[w].forward(o + b * od, l ? l + b * ld : nullptr, static_cast<int>(e - b),
                         mean + b * ad);
    });
    return;
  }
  c10::InferenceMode guard;
  const torch::Tensor to = torch::from_blob(const_cast<float*>(o), {rows, od});
  const torch::Tensor tl =
      l ? torch::from_blob(const_cast<float*>(l), {rows, ld}) : torch::Tensor();
  const torch::Tensor m = model_->action_mean(to, tl).contiguous();
  std::memcpy(mean, m.data_ptr<float>(), sizeof(float) * rows * ad);
}

void EpisodeWindow::add(env::EpisodeInfo e) {
  ++total;
  last.push_back(std::move(e));
  if (last.size() > kWindow) last.pop_front();
}

void EpisodeWindow::fill(IterationLog* l) const {
  if (last.empty()) {
    l->ep_rew_mean = l->ep_len_mean = l->mpe_mean = l->maxpe_mean = l->termination_rate =
        std::numeric_limits<double>::quiet_NaN();
    return;
  }
  double r = 0, len = 0, mpe = 0, maxpe = 0, term = 0;
  for (const auto& e : last) {
    r += e.ep_return;
    len += static_cast<double>(e.length);
    mpe += e.mpe;
    maxpe += e.maxpe;
    term += e.cause == "time_limit" ? 0.0 : 1.0;
  }
  const double n = static_cast<double>(last.size());
  l->ep_rew_mean = r / n;
  l->ep_len_mean = len / n;
  l->mpe_mean = mpe / n;
  l->maxpe_mean = maxpe / n;
  l->termination_rate = term / n;
}

CollectTimes collect_rollout(env::VecEnv& env, nn::ActorCriticImpl& model, ActorForward& actor,
                             bool fast, std::vector<Rng>& row_rng, RolloutBuffer& buf,
                             std::vector<EndedEpisode>& ended) {
  CollectTimes times;
  const int64_t T = buf.T, N = buf.N, od = buf.od, ld = buf.ld, ad = buf.ad;
  if (fast) actor.sync();
  std::vector<float> stdv(ad);
  {
    torch::NoGradGuard ng;
    const torch::Tensor s = torch::exp(model.log_std.detach()).contiguous();
    for (int64_t k = 0; k < ad; ++k) stdv[k] = s.data_ptr<float>()[k];
  }
  buf.boot_idx.clear();
  buf.boot_obs.clear();
  buf.boot_lam.clear();
  float* act = buf.actions.data_ptr<float>();
  float* rew = buf.rewards.data_ptr<float>();
  // a squashed Gaussian stores its sample u (PPO's ratio of squashed densities is the ratio of the
  // Gaussian's at u: the Jacobian of tanh cancels) and the environment receives tanh(u)
  const std::string& squash = model.config().action_squash;
  std::vector<float> env_act(squash == "none" ? 0 : static_cast<std::size_t>(N * ad));
  for (int64_t t = 0; t < T; ++t) {
    // Policy: one batched forward, then a Gaussian sample per row from the row's own stream.
    auto t0 = Clock::now();
    float* a_t = act + t * N * ad;
    actor.means(buf.obs_at(t), buf.lam_at(t), N, a_t, fast);
    actor.pool().parallel_for(static_cast<size_t>(N), [&](int, size_t b, size_t e) {
      for (size_t i = b; i < e; ++i)
        for (int64_t k = 0; k < ad; ++k)
          a_t[i * ad + k] += stdv[k] * static_cast<float>(row_rng[i].normal());
    });
    times.inference_s += seconds_since(t0);
    // Environment step: it writes the next row of the storage directly.
    t0 = Clock::now();
    env::StepOutputs out;
    out.obs = buf.obs_at(t + 1);
    out.lam = buf.lam_at(t + 1);
    out.reward = rew + t * N;
    out.terminated = buf.terminated.data() + t * N;
    out.truncated = buf.truncated.data() + t * N;
    out.final_obs = buf.final_obs.data();
    out.final_lam = ld > 0 ? buf.final_lam.data() : nullptr;
    if (env_act.empty()) {
      env.step(a_t, out);
    } else {
      std::copy(a_t, a_t + N * ad, env_act.begin());
      nn::squash_actions(squash, env_act.data(), N * ad);
      env.step(env_act.data(), out);
    }
    for (int64_t i = 0; i < N; ++i) {
      const int64_t k = t * N + i;
      buf.dones[k] = (buf.terminated[k] || buf.truncated[k]) ? 1 : 0;
      // Truncated (and not terminated): bootstrap from the final observation later.
      if (buf.truncated[k] && !buf.terminated[k]) {
        buf.boot_idx.push_back(k);
        buf.boot_obs.insert(buf.boot_obs.end(), buf.final_obs.begin() + i * od,
                            buf.final_obs.begin() + (i + 1) * od);
        if (ld > 0)
          buf.boot_lam.insert(buf.boot_lam.end(), buf.final_lam.begin() + i * ld,
                              buf.final_lam.begin() + (i + 1) * ld);
      }
    }
    for (auto& info : env.take_finished()) ended.push_back({t, std::move(info)});
    times.env_s += seconds_since(t0);
  }
  return times;
}

double evaluate_rollout(nn::ActorCriticImpl& model, double gamma, RolloutBuffer& buf,
                        nn::FusedActorCritic* fused) {
  const auto t0 = Clock::now();
  torch::NoGradGuard ng;
  const int64_t T = buf.T, N = buf.N, od = buf.od, ld = buf.ld, ad = buf.ad, S = T * N;
  const torch::Tensor o = buf.obs.narrow(0, 0, T).reshape({S, od});
  const torch::Tensor l = ld > 0 ? buf.lam.narrow(0, 0, T).reshape({S, ld}) : torch::Tensor();
  const torch::Tensor a = buf.actions.reshape({S, ad});
  for (int64_t c0 = 0; c0 < S; c0 += kEvalChunk) {
    const int64_t len = std::min(kEvalChunk, S - c0);
    const torch::Tensor oc = o.narrow(0, c0, len), ac = a.narrow(0, c0, len);
    const torch::Tensor lc = ld > 0 ? l.narrow(0, c0, len) : torch::Tensor();
    if (fused) {
      fused->forward(oc, lc);
      buf.log_prob.narrow(0, c0, len)
          .copy_(nn::gaussian_log_prob(fused->mean(), model.log_std, ac));
      buf.values.narrow(0, c0, len).copy_(fused->value());
      continue;
    }
    const nn::Evaluation ev = model.evaluate(oc, lc, ac);
    buf.log_prob.narrow(0, c0, len).copy_(ev.log_prob.reshape({len}));
    buf.values.narrow(0, c0, len).copy_(ev.value.reshape({len}));
  }
  buf.last_values.copy_(
      model.value(buf.obs[T], ld > 0 ? buf.lam[T] : torch::Tensor()).reshape({N}));
  if (!buf.boot_idx.empty()) {
    const int64_t B = static_cast<int64_t>(buf.boot_idx.size());
    const torch::Tensor bo = torch::from_blob(buf.boot_obs.data(), {B, od});
    const torch::Tensor bl =
        ld > 0 ? torch::from_blob(buf.boot_lam.data(), {B, ld}) : torch::Tensor();
    const torch::Tensor bv = model.value(bo, bl).reshape({B}).contiguous();
    add_time_limit_bootstrap(buf.rewards.data_ptr<float>(), buf.boot_idx.data(),
                             bv.data_ptr<float>(), B, gamma);
  }
  return seconds_since(t0);
}

}  // namespace hyperrl::rl
