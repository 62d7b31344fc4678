// `hyperrl fly policy.pt --scenario static|flutter|nominal --episode K [--trace out.csv]`: one
// closed-loop evaluation episode flown by an exported TorchScript file, printing MPE and
// MaxPE — the proof that the artefact a user deploys is the one that was trained. Episode K is the
// same episode `hyperrl eval` flies as number K of that protocol's set (same set seed).
#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/scenario.h"
#include "hyperrl/env/trace.h"
#include "hyperrl/eval/protocol.h"

namespace hyperrl::cli {

void add_fly_command(CLI::App& app) {
  struct Opts {
    std::string policy, scenario = "static", trace;
    int64_t episode = 0;
    EnvOptions env;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "fly", "Fly one evaluation episode with an exported policy; print MPE/MaxPE");
  sub->add_option("policy", o->policy,
                  "exported TorchScript file (or a run directory / weights file, or the built-in "
                  "controller autopilot or autopilot_lambda)")
      ->required();
  sub->add_option("--scenario", o->scenario, "episode set: static | flutter | nominal")
      ->check(CLI::IsMember({"static", "flutter", "nominal"}))
      ->capture_default_str();
  sub->add_option("--episode", o->episode, "episode index K within the set")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--trace", o->trace, "write the episode's per-step history to this CSV");
  o->env.add(sub, "seed of the episode set (as hyperrl eval --seed; default: env.eval_seed)");
  on_run(sub, [o] {
    env::EnvConfig cfg = o->env.load();
    std::unique_ptr<eval::Policy> policy = eval::load_policy_or_controller(o->policy, cfg);
    cfg.mode = "eval";
    if (o->env.seed >= 0) cfg.eval_seed = o->env.seed;
    const env::EpisodeSet episode = cfg.eval_set(env::parse_protocol(o->scenario), 1, o->episode);
    env::FlightEnvOptions eo;
    eo.num_envs = 1;
    eo.episodes = episode;
    eo.threads = 1;
    env::FlightVecEnv venv(cfg, eo);

    // Closed loop: observation -> exported policy -> environment, once, tracing as it flies.
    std::ostringstream trace;  // written whole and atomically at the end (write_file_atomic)
    const auto act = [&](const float* obs, const float* lam, int n, float* actions) {
      policy->act(obs, lam, n, actions);
    };
    const env::EpisodeInfo e =
        env::run_episodes(venv, episode, act,
                          o->trace.empty() ? env::StepObserver() : env::trace_writer(venv, trace),
                          [&](const uint8_t* first, int n) { policy->start(first, n); })
            .front();
    std::printf("%s: %s episode %lld (%s, %s, lambda %.3f), %lld steps, end: %s\n",
                policy->label().c_str(), o->scenario.c_str(), static_cast<long long>(e.index),
                e.scenario.c_str(), e.actuator.c_str(), e.lam_bar, static_cast<long long>(e.length),
                e.cause.c_str());
    if (!o->trace.empty()) write_file_atomic(o->trace, trace.str());
    std::printf("  MPE %.3f m, MaxPE %.3f m, return %.2f\n", e.mpe, e.maxpe, e.ep_return);
    if (!o->trace.empty())
      std::printf("  trace: %s (%lld steps)\n", o->trace.c_str(), static_cast<long long>(e.length));
    return 0;
  });
}

}  // namespace hyperrl::cli
