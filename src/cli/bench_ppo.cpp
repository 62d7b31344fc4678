// `hyperrl bench ppo`: PPO learner throughput (sample-epochs/s of the update) per architecture and
// minibatch size on the flight task's sizes, and with --pendulum the wall time of Pendulum PPO
// with RLtools' configuration. Numbers, not tests (best of several repetitions).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "commands.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/trainer.h"
#include "hyperrl/tasks/registry.h"

namespace hyperrl::cli {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

nn::ModelConfig model_of(const std::string& name) {
  nn::ModelConfig m;
  if (name == "mlp") return m;
  if (name == "film" || name == "film_hc") {
    m.kind = "film";
  } else if (name.rfind("lora", 0) == 0 && name.size() > 4) {
    m.kind = "lora";
    m.lora_rank = std::stoi(name.substr(4));
  } else {
    throw Error("bench ppo: unknown architecture '" + name + "' (mlp, film_hc, lora64, ...)");
  }
  m.hyper_critic = name.size() > 3 && name.compare(name.size() - 3, 3, "_hc") == 0;
  return m;
}

// Learner sample-epochs/s of one PPO epoch over `samples` random rows, λ from the failure grid.
void bench_learner(const std::vector<std::string>& archs, const std::vector<int>& batches,
                   int64_t samples, int reps, const std::vector<bool>& fused_modes) {
  const env::TaskSpec spec = env::flight_task_spec("");  // the default flight task's sizes
  const nn::Dims dims{spec.obs_dim(), spec.lam_dim(), spec.act_dim()};
  const auto grid = spec.failure_grid();
  torch::manual_seed(0);
  torch::Tensor lam = torch::zeros({samples, dims.lam});
  for (int64_t i = 0; i < samples; ++i)  // a handful of distinct rows, as in real rollouts
    lam[i] = torch::tensor(grid[static_cast<std::size_t>(i * 7) % grid.size()]);
  for (const int batch : batches) {
    for (const std::string& name : archs) {
      for (const bool fused : fused_modes) {
        torch::manual_seed(0);
        auto model = nn::make_actor_critic(model_of(name), dims);
        rl::RolloutTensors d;
        d.obs = torch::rand({samples, dims.obs}) * 2 - 1;
        d.lam = lam;
        d.actions = torch::randn({samples, dims.act});
        {
          torch::NoGradGuard ng;
          const auto ev = model->evaluate(d.obs, d.lam, d.actions);
          d.old_log_prob = ev.log_prob.clone();
          d.old_values = ev.value.clone();
        }
        d.advantages = torch::randn({samples});
        d.returns = d.old_values + d.advantages;
        rl::PpoConfig pc;
        pc.batch_size = batch;
        pc.n_epochs = 1;
        pc.fused_update = fused;
        rl::PpoLearner learner(model, pc);
        Rng rng(1, 2);
        auto perm = [&](int64_t n) { return rl::random_permutation(n, rng); };
        learner.update(d, 1.0, perm);  // warm-up
        double best = 1e9;
        for (int rep = 0; rep < reps; ++rep) {
          const auto t0 = Clock::now();
          for (int e = 0; e < 3; ++e) learner.update(d, 1.0, perm);
          best = std::min(best, since(t0) / 3);
        }
        std::printf(
            "learner %-9s batch %5d %-8s: %9.0f sample-epochs/s (%.2f ms per epoch of %lld)\n",
            name.c_str(), batch, learner.fused() ? "fused" : "autograd", samples / best, best * 1e3,
            static_cast<long long>(samples));
      }
    }
  }
}

// Pendulum PPO with RLtools' configuration: 300k steps, 4 envs x 1024 steps, 64-64 tanh actor and
// critic, batch 256, 2 epochs; wall time split into rollout, inference, GAE and update, with the
// update on `threads` threads (RLtools' own loop runs on one).
void bench_pendulum(bool fused, int threads) {
  tasks::ExperimentConfig c;
  c.run.task = "pendulum";
  c.run.threads = 1;
  c.run.torch_threads = threads;
  c.ppo.n_envs = 4;
  c.ppo.n_steps = 1024;
  c.ppo.batch_size = 256;
  c.ppo.n_epochs = 2;
  c.ppo.lr = 1e-3;
  c.ppo.gamma = 0.9;
  c.ppo.total_timesteps = 300000;
  c.ppo.eval_every = 0;
  c.ppo.fused_update = fused;
  const auto t0 = Clock::now();
  const auto t = tasks::make_trainer(c);
  double rollout = 0, inference = 0, gae = 0, update = 0;
  rl::IterationLog l;
  while (!t->finished()) {
    l = t->iterate();
    rollout += l.rollout_s;
    inference += l.inference_s;
    gae += l.gae_s;
    update += l.update_s;
  }
  std::printf(
      "pendulum rltools-config %-8s %d update thread(s): %lld steps in %.2f s (rollout %.2f, "
      "inference %.2f, gae %.3f, update %.2f); final ep_rew_mean %.1f\n",
      fused ? "fused" : "autograd", t->learner_threads(),
      static_cast<long long>(t->num_timesteps()), since(t0), rollout, inference, gae, update,
      l.ep_rew_mean);
}

}  // namespace

void add_bench_ppo_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> archs = {"mlp", "film_hc", "lora64"};
    std::vector<int> batches = {512, 1024, 4096};
    int64_t samples = 4096;
    int reps = 3;
    bool pendulum = false;
    std::string update = "both";
  };
  auto o = std::make_shared<Opts>();
  auto* sub = bench_command(app)->add_subcommand(
      "ppo", "PPO learner sample-epochs/s per architecture and minibatch; Pendulum wall time");
  sub->add_option("--arch", o->archs, "architectures")->delimiter(',')->capture_default_str();
  sub->add_option("--batch", o->batches, "minibatch sizes")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--samples", o->samples, "rollout rows per epoch")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--reps", o->reps, "timed repetitions of 3 epochs; the best is reported")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--update", o->update, "the learner's pass: fused, autograd or both")
      ->check(CLI::IsMember({"fused", "autograd", "both"}))
      ->capture_default_str();
  sub->add_flag("--pendulum", o->pendulum,
                "also train Pendulum for 300k steps with RLtools' configuration (wall time)");
  on_run(sub, [o] {
    at::set_num_threads(1);
    std::vector<bool> modes;
    if (o->update != "autograd") modes.push_back(true);
    if (o->update != "fused") modes.push_back(false);
    bench_learner(o->archs, o->batches, o->samples, o->reps, modes);
    if (o->pendulum)
      for (const bool fused : modes)
        for (const int threads : {1, 2}) bench_pendulum(fused, threads);
    return 0;
  });
}

}  // namespace hyperrl::cli
