// PPO pieces against golden values from tools/ppo_golden.py (an independent NumPy/PyTorch
// re-implementation of SB3 2.x and Gymnasium's Pendulum-v1, run on the same torch build).
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "golden_io.h"
#include "hyperrl/env/pendulum.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/gae.h"
#include "hyperrl/rl/ppo.h"

using hyperrl::test::Golden;
namespace rl = hyperrl::rl;

namespace {

float max_abs_diff(const float* a, const std::vector<float>& b) {
  float m = 0;
  for (size_t i = 0; i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

torch::Tensor tensor_of(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat).clone();
}

}  // namespace

TEST_CASE("GAE with the time-limit bootstrap matches SB3 bitwise", "[rl][golden]") {
  const Golden g("gae.txt");
  const int64_t T = static_cast<int64_t>(g["shape"][0]), N = static_cast<int64_t>(g["shape"][1]);
  std::vector<float> rewards = g.f("raw_rewards");
  const auto terminated = g["terminated"], truncated = g["truncated"];
  const auto terminal_values = g.f("terminal_values");
  // Fold γ V(final_obs) into truncated (and not terminated) steps, as collect_rollouts does.
  std::vector<int64_t> idx;
  std::vector<float> fv;
  std::vector<uint8_t> dones(T * N);
  for (int64_t k = 0; k < T * N; ++k) {
    dones[k] = (terminated[k] != 0 || truncated[k] != 0) ? 1 : 0;
    if (truncated[k] != 0 && terminated[k] == 0) {
      idx.push_back(k);
      fv.push_back(terminal_values[k]);
    }
  }
  REQUIRE(!idx.empty());
  rl::add_time_limit_bootstrap(rewards.data(), idx.data(), fv.data(),
                               static_cast<int64_t>(idx.size()), g.scalar("gamma"));
  CHECK(max_abs_diff(rewards.data(), g.f("rewards")) == 0.0f);

  const auto values = g.f("values"), last_values = g.f("last_values");
  std::vector<float> adv(T * N), ret(T * N);
  rl::compute_gae(T, N, rewards.data(), values.data(), dones.data(), last_values.data(),
                  g.scalar("gamma"), g.scalar("gae_lambda"), adv.data(), ret.data());
  CHECK(max_abs_diff(adv.data(), g.f("advantages")) == 0.0f);
  CHECK(max_abs_diff(ret.data(), g.f("returns")) == 0.0f);
}

TEST_CASE("truncation bootstraps and termination does not (closed form)", "[rl][unit]") {
  // One step, three envs: nothing ended, terminated, truncated. γ = 0.5, λ = 1.
  const double gamma = 0.5;
  std::vector<float> rewards = {1.0f, 1.0f, 1.0f}, values = {0.25f, 0.25f, 0.25f};
  const std::vector<float> last_values = {2.0f, 2.0f, 2.0f};  // V(obs after the step / after reset)
  const std::vector<uint8_t> dones = {0, 1, 1};
  const int64_t trunc_idx = 2;
  const float v_final = 4.0f;  // V(final_obs) of the truncated row
  rl::add_time_limit_bootstrap(rewards.data(), &trunc_idx, &v_final, 1, gamma);
  std::vector<float> adv(3), ret(3);
  rl::compute_gae(1, 3, rewards.data(), values.data(), dones.data(), last_values.data(), gamma, 1.0,
                  adv.data(), ret.data());
  CHECK(adv[0] == Approx(1.0 + 0.5 * 2.0 - 0.25));  // continues: bootstraps from the next value
  CHECK(adv[1] == Approx(1.0 - 0.25));              // terminated: no bootstrap at all
  CHECK(adv[2] == Approx(1.0 + 0.5 * 4.0 - 0.25));  // truncated: bootstraps from V(final_obs) only
  CHECK(ret[2] == Approx(adv[2] + 0.25));
}

TEST_CASE("PPO loss terms and their gradients match SB3", "[rl][golden]") {
  const Golden g("loss.txt");
  const int64_t M = static_cast<int64_t>(g.scalar("M"));
  for (const std::string c : {"noclip", "vfclip"}) {
    auto log_prob = tensor_of(g.f("log_prob"), {M}).requires_grad_(true);
    auto entropy = tensor_of(g.f("entropy"), {M}).requires_grad_(true);
    auto values = tensor_of(g.f("values"), {M}).requires_grad_(true);
    rl::RolloutTensors mb;
    mb.old_log_prob = tensor_of(g.f("old_log_prob"), {M});
    mb.old_values = tensor_of(g.f("old_values"), {M});
    mb.advantages = tensor_of(g.f("advantages"), {M});
    mb.returns = tensor_of(g.f("returns"), {M});
    rl::LossOptions opt;
    opt.clip_range = 0.2;
    opt.clip_range_vf = c == "vfclip" ? 0.3 : 0.0;
    opt.ent_coef = 0.01;
    opt.vf_coef = 0.5;
    const rl::LossTerms t = rl::ppo_loss({log_prob, entropy, values, torch::Tensor()}, mb, opt);
    t.loss.backward();
    INFO("case " << c);
    CHECK(t.loss.item<float>() == Approx(g.scalar(c + ".loss")).epsilon(1e-6));
    CHECK(t.policy_loss.item<float>() == Approx(g.scalar(c + ".policy_loss")).epsilon(1e-6));
    CHECK(t.value_loss.item<float>() == Approx(g.scalar(c + ".value_loss")).epsilon(1e-6));
    CHECK(t.entropy_loss.item<float>() == Approx(g.scalar(c + ".entropy_loss")).epsilon(1e-6));
    CHECK(t.approx_kl.item<float>() == Approx(g.scalar(c + ".approx_kl")).epsilon(1e-6));
    CHECK(t.clip_fraction.item<float>() == Approx(g.scalar(c + ".clip_fraction")));
    CHECK(g.scalar(c + ".clip_fraction") > 0.0);  // the clip is exercised
    CHECK(max_abs_diff(log_prob.grad().data_ptr<float>(), g.f(c + ".grad_log_prob")) < 1e-7f);
    CHECK(max_abs_diff(entropy.grad().data_ptr<float>(), g.f(c + ".grad_entropy")) < 1e-7f);
    CHECK(max_abs_diff(values.grad().data_ptr<float>(), g.f(c + ".grad_values")) < 1e-7f);
  }
}

TEST_CASE("full PPO updates (epochs, minibatches, Adam, clipping, target KL) match SB3",
          "[rl][golden]") {
  const Golden g("update.txt");
  hyperrl::nn::ModelConfig mc;
  mc.kind = "mlp";
  mc.hidden = {static_cast<int>(g["hidden"][0]), static_cast<int>(g["hidden"][1])};
  const hyperrl::nn::Dims dims{static_cast<int>(g["dims"][0]), static_cast<int>(g["dims"][1]),
                               static_cast<int>(g["dims"][2])};
  const int64_t S = static_cast<int64_t>(g["sizes"][0]);
  rl::RolloutTensors data;
  data.obs = tensor_of(g.f("obs"), {S, dims.obs});
  data.lam = tensor_of(g.f("lam"), {S, dims.lam});
  data.actions = tensor_of(g.f("actions"), {S, dims.act});
  data.old_log_prob = tensor_of(g.f("old_log_prob"), {S});
  data.old_values = tensor_of(g.f("old_values"), {S});
  data.advantages = tensor_of(g.f("advantages"), {S});
  data.returns = tensor_of(g.f("returns"), {S});
  const std::vector<std::vector<int64_t>> perms = {
      std::vector<int64_t>(g["perm0"].begin(), g["perm0"].end()),
      std::vector<int64_t>(g["perm1"].begin(), g["perm1"].end())};

  for (const std::string c : {"a", "b"}) {
    INFO("case " << c);
    auto model = hyperrl::nn::make_actor_critic(mc, dims);
    {
      torch::NoGradGuard ng;
      for (auto& kv : model->named_parameters()) {
        const auto v = g.f("init." + kv.key());
        REQUIRE(static_cast<int64_t>(v.size()) == kv.value().numel());
        kv.value().copy_(tensor_of(v, kv.value().sizes().vec()));
      }
    }
    // The old log-probs of the golden were computed by torch.distributions.Normal: ours agree.
    {
      torch::NoGradGuard ng;
      const auto ev = model->evaluate(data.obs, data.lam, data.actions);
      CHECK((ev.log_prob - data.old_log_prob).abs().max().item<float>() < 2e-6f);
      CHECK((ev.value - data.old_values).abs().max().item<float>() < 2e-6f);
    }
    const auto& k = g[c + ".config"];
    rl::PpoConfig pc;
    pc.batch_size = static_cast<int>(g["sizes"][1]);
    pc.n_epochs = static_cast<int>(g["sizes"][2]);
    pc.lr = k[0];
    pc.clip_range = k[1];
    pc.clip_range_vf = k[2];
    pc.ent_coef = k[3];
    pc.vf_coef = k[4];
    pc.max_grad_norm = k[5];
    pc.target_kl = k[6];
    rl::PpoLearner learner(model, pc);
    int epoch = 0;
    const rl::UpdateStats s = learner.update(data, 1.0, [&](int64_t) { return perms.at(epoch++); });
    const auto& st = g[c + ".stats"];
    CHECK(s.policy_gradient_loss == Approx(st[0]).margin(1e-6));
    CHECK(s.value_loss == Approx(st[1]).epsilon(1e-5));
    CHECK(s.entropy_loss == Approx(st[2]).epsilon(1e-6));
    CHECK(s.clip_fraction == Approx(st[3]).margin(1e-9));
    CHECK(s.approx_kl == Approx(st[4]).epsilon(1e-3).margin(1e-7));
    CHECK(s.loss == Approx(st[5]).epsilon(1e-5));
    CHECK(s.minibatch_steps == static_cast<int64_t>(st[6]));
    CHECK(s.epochs == static_cast<int>(st[7]));
    CHECK(s.early_stopped == (c == "b"));
    float worst = 0;
    for (auto& kv : model->named_parameters()) {
      const float d =
          max_abs_diff(kv.value().contiguous().data_ptr<float>(), g.f(c + ".final." + kv.key()));
      INFO(kv.key() << " max |Δ| " << d);
      CHECK(d < 1e-5f);
      worst = std::max(worst, d);
    }
    WARN("update case " << c << ": max |param - SB3 golden| = " << worst);
  }
}

TEST_CASE("Pendulum-v1 steps match Gymnasium", "[rl][golden]") {
  const Golden g("pendulum.txt");
  for (int c = 0; c < 3; ++c) {
    const std::string p = "c" + std::to_string(c) + ".";
    double th = g[p + "init"][0], thdot = g[p + "init"][1];
    const auto actions = g.f(p + "actions");
    const auto obs = g.f(p + "obs"), rewards = g.f(p + "rewards");
    float worst_obs = 0, worst_r = 0;
    for (size_t k = 0; k < actions.size(); ++k) {
      const float r = hyperrl::env::pendulum_step(10.0, actions[k], &th, &thdot);
      float o[3];
      hyperrl::env::pendulum_observe(th, thdot, o);
      for (int j = 0; j < 3; ++j) worst_obs = std::max(worst_obs, std::abs(o[j] - obs[3 * k + j]));
      worst_r = std::max(worst_r, std::abs(r - rewards[k]));
    }
    CHECK(worst_obs <= 1e-6f);
    CHECK(worst_r <= 1e-5f);
    CHECK(th == Approx(g[p + "final_state"][0]).epsilon(1e-12));
    CHECK(thdot == Approx(g[p + "final_state"][1]).epsilon(1e-12));
  }
}
