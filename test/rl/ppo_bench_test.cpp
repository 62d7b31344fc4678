// PPO benchmarks, hidden from normal test runs (numbers are reported, never asserted):
//   build-rl/test/hyperrl_torch_tests "[.ppo_bench]" -s
// Learner samples/s per epoch for MLP, FiLM+HC and LoRA(64); rollout inference, plain-C++ snapshot
// forward against torch; Pendulum PPO with RLtools' configuration (wall time).
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>

#include "env_registry.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fast_actor.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/trainer.h"

namespace rl = hyperrl::rl;
namespace nn = hyperrl::nn;

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

nn::ModelConfig model_of(const std::string& name) {
  nn::ModelConfig m;
  if (name == "film_hc") {
    m.kind = "film";
    m.hyper_critic = true;
  } else if (name == "lora64") {
    m.kind = "lora";
    m.lora_rank = 64;
  }
  return m;
}

// λ rows drawn from the training grid (a handful of distinct values, as in real rollouts).
torch::Tensor grid_lambda(int64_t S) {
  const auto grid = nn::failure_grid(nn::training_lambda_values());
  auto lam = torch::zeros({S, 6});
  for (int64_t i = 0; i < S; ++i)
    for (int j = 0; j < 6; ++j) lam[i][j] = grid[(i * 7) % grid.size()][j];
  return lam;
}
}  // namespace

TEST_CASE("learner samples per second per epoch", "[.ppo_bench]") {
  torch::manual_seed(0);
  at::set_num_threads(1);
  const int64_t S = 4096;
  for (const int batch : {512, 1024, 4096}) {
    for (const std::string name : {"mlp", "film_hc", "lora64"}) {
      const nn::Dims dims{34, 6, 4};
      auto model = nn::make_actor_critic(model_of(name), dims);
      rl::RolloutTensors d;
      d.obs = torch::rand({S, 34}) * 2 - 1;
      d.lam = grid_lambda(S);
      d.actions = torch::randn({S, 4});
      {
        torch::NoGradGuard ng;
        const auto ev = model->evaluate(d.obs, d.lam, d.actions);
        d.old_log_prob = ev.log_prob.clone();
        d.old_values = ev.value.clone();
      }
      d.advantages = torch::randn({S});
      d.returns = d.old_values + d.advantages;
      rl::PpoConfig pc;
      pc.batch_size = batch;
      pc.n_epochs = 1;
      rl::PpoLearner learner(model, pc);
      hyperrl::Rng rng(1, 2);
      auto perm = [&](int64_t n) { return rl::random_permutation(n, rng); };
      learner.update(d, 1.0, perm);  // warm-up
      double best = 1e9;
      for (int rep = 0; rep < 3; ++rep) {
        const auto t0 = Clock::now();
        for (int e = 0; e < 3; ++e) learner.update(d, 1.0, perm);
        best = std::min(best, since(t0) / 3);
      }
      std::printf("learner %-8s batch %5d: %8.0f sample-epochs/s (%.2f ms per epoch of %lld)\n",
                  name.c_str(), batch, S / best, best * 1e3, static_cast<long long>(S));
    }
  }
}

TEST_CASE("rollout inference: snapshot forward vs torch", "[.ppo_bench]") {
  at::set_num_threads(1);
  for (const std::string name : {"mlp", "film_hc", "lora64"}) {
    for (const int64_t N : {64, 256, 1024}) {
      auto model = nn::make_actor_critic(model_of(name), nn::Dims{34, 6, 4});
      const auto obs = (torch::rand({N, 34}) * 2 - 1).contiguous();
      const auto lam = grid_lambda(N).contiguous();
      std::vector<float> out(N * 4);
      nn::FastActor fast(model->actor_snapshot());
      const int reps = static_cast<int>(200000 / N) + 10;
      auto t0 = Clock::now();
      for (int r = 0; r < reps; ++r)
        fast.forward(obs.data_ptr<float>(), lam.data_ptr<float>(), N, out.data());
      const double tf = since(t0) / reps;
      t0 = Clock::now();
      {
        c10::InferenceMode g;
        for (int r = 0; r < reps; ++r) {
          const auto m = model->action_mean(obs, lam);
          (void)m;
        }
      }
      const double tt = since(t0) / reps;
      std::printf("inference %-8s N %5lld: fast %8.1f us  torch %8.1f us  (%.1fx)\n", name.c_str(),
                  static_cast<long long>(N), tf * 1e6, tt * 1e6, tt / tf);
    }
  }
}

TEST_CASE("Pendulum PPO with RLtools' configuration", "[.ppo_bench]") {
  // 300k steps, 4 envs x 1024 steps, 64-64 tanh actor and critic, batch 256, 2 epochs.
  rl::ExperimentConfig c;
  c.run.task = "pendulum";
  c.run.threads = 1;
  c.run.torch_threads = 1;
  c.ppo.n_envs = 4;
  c.ppo.n_steps = 1024;
  c.ppo.batch_size = 256;
  c.ppo.n_epochs = 2;
  c.ppo.lr = 1e-3;
  c.ppo.gamma = 0.9;
  c.ppo.total_timesteps = 300000;
  c.ppo.eval_every = 0;
  const auto t0 = Clock::now();
  rl::Trainer t(c, hyperrl::cli::make_train_envs(c));
  double rollout = 0, inference = 0, gae = 0, update = 0;
  rl::IterationLog l;
  while (!t.finished()) {
    l = t.iterate();
    rollout += l.rollout_s;
    inference += l.inference_s;
    gae += l.gae_s;
    update += l.update_s;
  }
  const double wall = since(t0);
  std::printf(
      "pendulum rltools-config: %lld steps in %.2f s (rollout %.2f, inference %.2f, gae %.3f, "
      "update %.2f); final ep_rew_mean %.1f\n",
      static_cast<long long>(t.num_timesteps()), wall, rollout, inference, gae, update,
      l.ep_rew_mean);
}
