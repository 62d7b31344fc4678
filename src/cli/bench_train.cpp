// `hyperrl bench train [EXPERIMENT.yaml] [--set k=v]...`: end-to-end training throughput of an
// experiment as it is configured (env-steps/s and seconds per iteration), split into rollout (env
// stepping), inference (policy forward, sampling, the value pass), GAE and the PPO update, so a
// user can see where an iteration goes before choosing threads, batch sizes or epochs. Writes no
// run directory and skips validation. Numbers, not tests: medians over the timed iterations.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

#include "commands.h"
#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/trainer.h"
#include "hyperrl/tasks/registry.h"

namespace hyperrl::cli {

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

}  // namespace

void add_bench_train_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
    int iterations = 5;
    int warmup = 1;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = bench_command(app)->add_subcommand(
      "train", "End-to-end training env-steps/s of an experiment, split into its stages");
  sub->add_option("file", o->file, "experiment YAML (default: the built-in quick experiment)");
  sub->add_option("--set", o->sets, "override a key, as for train (repeatable)");
  sub->add_option("--iterations", o->iterations, "timed iterations (the median is reported)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  sub->add_option("--warmup", o->warmup, "untimed iterations first")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  on_run(sub, [o] {
    tasks::ExperimentConfig cfg = tasks::load_experiment(o->file, o->sets);
    cfg.ppo.eval_every = 0;  // training only: validation is another workload
    const int64_t per_iter = cfg.ppo.n_envs * cfg.ppo.n_steps;
    cfg.ppo.total_timesteps = per_iter * (o->warmup + o->iterations);
    const auto trainer = tasks::make_trainer(cfg);
    const auto& model = *trainer->model();
    std::printf(
        "bench train: %s, %s (%lld parameters) on %s; %lld envs x %lld steps, batch %lld, "
        "%d epochs; %d env workers, the update on %d thread(s)\n",
        o->file.empty() ? "<built-in quick>" : o->file.c_str(), model.architecture().c_str(),
        static_cast<long long>(model.parameter_count().real), cfg.run.task.c_str(),
        static_cast<long long>(cfg.ppo.n_envs), static_cast<long long>(cfg.ppo.n_steps),
        static_cast<long long>(cfg.ppo.batch_size), cfg.ppo.n_epochs, cfg.run.threads,
        trainer->learner_threads());
    std::printf("  %s\n", cpu_model().c_str());  // `hyperrl bench` has printed the BLAS
    for (int i = 0; i < o->warmup; ++i) trainer->iterate();
    std::vector<double> wall, rollout, inference, gae, update;
    for (int i = 0; i < o->iterations; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const rl::IterationLog l = trainer->iterate();
      wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      rollout.push_back(l.rollout_s);
      inference.push_back(l.inference_s);
      gae.push_back(l.gae_s);
      update.push_back(l.update_s);
    }
    const double w = median(wall);
    const auto part = [&](const char* name, double s) {
      std::printf("  %-10s %9.4f s  %5.1f %%\n", name, s, 100.0 * s / w);
    };
    std::printf("  %.0f env-steps/s, %.4f s per iteration of %lld steps (median of %d)\n",
                static_cast<double>(per_iter) / w, w, static_cast<long long>(per_iter),
                o->iterations);
    const double r = median(rollout), inf = median(inference), g = median(gae), u = median(update);
    part("rollout", r);
    part("inference", inf);
    part("gae", g);
    part("update", u);
    part("other", std::max(0.0, w - r - inf - g - u));
    return 0;
  });
}

}  // namespace hyperrl::cli
