// `hyperrl bench env`: full environment steps/s (dynamics, disturbances, reference, reward,
// observation, auto-reset) with random actions, plus the per-phase cost on worker 0.
#include <chrono>
#include <cstdio>
#include <vector>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"

namespace hyperrl::cli {

void add_bench_env_command(CLI::App& app) {
  struct Opts {
    int envs = 4096;
    int threads = 2;
    int steps = 500;
    int warmup = 50;
    double amplitude = 0.3;
    EnvOptions env;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = bench_command(app)->add_subcommand(
      "env",
      "Full path-following env steps/s with random actions (observation and reward included)");
  sub->add_option("--envs", o->envs, "Rows N")->capture_default_str();
  sub->add_option("--threads", o->threads, "Worker threads")->capture_default_str();
  sub->add_option("--steps", o->steps, "Timed steps")->capture_default_str();
  sub->add_option("--warmup", o->warmup, "Untimed steps first")->capture_default_str();
  sub->add_option("--amplitude", o->amplitude, "Random actions ~ U[-a, a]")->capture_default_str();
  o->env.add(sub,
             "seed of the episodes (the training stream of run.seed S; with env.mode=eval, the "
             "static set of env.eval_seed S; default: 1 and env.eval_seed)");
  on_run(sub, [o]() -> int {
    env::EnvConfig cfg = o->env.load();
    env::FlightEnvOptions opt;
    opt.num_envs = o->envs;
    opt.threads = o->threads;
    if (cfg.mode == "eval") {
      if (o->env.seed >= 0) cfg.eval_seed = o->env.seed;
      opt.episodes = cfg.eval_set(env::Protocol::kStatic, -1);
    } else if (o->env.seed >= 0) {
      opt.episodes =
          env::EpisodeSet{env::Protocol::kTrain, static_cast<uint64_t>(o->env.seed), 0, -1};
    }
    env::FlightVecEnv e(cfg, opt);
    const std::size_t n = static_cast<std::size_t>(o->envs);
    env::StepBuffers b(e);
    const env::StepOutputs out = b.outputs();
    e.reset(out);
    // random actions: a few pre-drawn batches, cycled (drawing is not part of the env's cost)
    Rng r(1, 1);
    std::vector<std::vector<float>> acts(8, std::vector<float>(n * env::kActDim));
    for (auto& a : acts)
      for (auto& v : a) v = static_cast<float>(r.uniform(-o->amplitude, o->amplitude));
    for (int k = 0; k < o->warmup; ++k) e.step(acts[k % 8].data(), out);
    e.take_finished();
    e.set_profiling(true);
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < o->steps; ++k) e.step(acts[k % 8].data(), out);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t ended = e.take_finished().size();
    const env::StepProfile p = e.profile();
    const double rate = static_cast<double>(n) * o->steps / s;
    std::printf(
        "bench env: N = %d, threads = %d, steps = %d: %.3f s, %.2f M env-steps/s "
        "(%.1f ns per env-step per thread), %zu episodes ended\n",
        o->envs, o->threads, o->steps, s, rate / 1e6, 1e9 * s * o->threads / (n * o->steps), ended);
    const double ps = 1e6 / static_cast<double>(p.steps);
    std::printf(
        "worker 0, us per step: actions %.1f | dynamics %.1f | disturbances %.1f | "
        "segments %.1f | reward+obs %.1f | outputs+resets %.1f | wall %.1f\n",
        p.act * ps, p.sim * ps, p.disturb * ps, p.reference * ps, p.obs * ps, p.finish * ps,
        p.total * ps);
    return 0;
  });
}

}  // namespace hyperrl::cli
