// `hyperrl simulate`: flies one evaluation episode open-loop on the trim command (action 0) and
// writes the full state, command, reference, disturbance and λ history as CSV.
#include <algorithm>
#include <cstdio>
#include <sstream>
#include <vector>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/trace.h"

namespace hyperrl::cli {

void add_simulate_command(CLI::App& app) {
  struct Opts {
    std::string controller = "trim";
    std::string scenario = "static";
    int64_t episode = 0;
    std::string trace = "trace.csv";
    EnvOptions env;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("simulate", "Fly one evaluation episode open-loop and write a trace");
  sub->add_option("--controller", o->controller, "trim (action 0: the reference trim command)")
      ->check(CLI::IsMember({"trim"}))
      ->capture_default_str();
  sub->add_option("--scenario", o->scenario, "static | flutter | nominal (evaluation sets)")
      ->check(CLI::IsMember({"static", "flutter", "nominal"}))
      ->capture_default_str();
  sub->add_option("--episode", o->episode, "Episode index K of the set")->capture_default_str();
  sub->add_option("--trace", o->trace, "Output CSV")->capture_default_str();
  o->env.add(sub, "seed of the episode set (as hyperrl eval --seed; default: env.eval_seed)");
  on_run(sub, [o]() -> int {
    env::EnvConfig cfg = o->env.load();
    cfg.mode = "eval";
    if (o->env.seed >= 0) cfg.eval_seed = o->env.seed;
    env::FlightEnvOptions opt;
    opt.num_envs = 1;
    opt.episodes = cfg.eval_set(env::parse_protocol(o->scenario), 1, o->episode);
    env::FlightVecEnv e(cfg, opt);
    std::ostringstream f;
    const env::StepObserver trace = env::trace_writer(e, f);
    env::ScenarioSpec spec;
    const auto observe = [&](int64_t step, const std::vector<env::EpisodeInfo>& ended) {
      if (step == 0) spec = e.scenario(0);
      trace(step, ended);
    };
    const auto trim = [](const float*, const float*, int n, float* actions) {
      std::fill(actions, actions + static_cast<std::ptrdiff_t>(n) * env::kActDim, 0.0f);
    };
    const std::vector<env::EpisodeInfo> done = env::run_episodes(e, opt.episodes, trim, observe);
    write_file_atomic(o->trace, f.str());
    const env::EpisodeInfo& d = done.front();
    std::printf(
        "episode %lld (%s, %s, lambda %.3f, onset step %lld): %lld steps, end %s, "
        "MPE %.2f m, MaxPE %.2f m, return %.2f -> %s\n",
        static_cast<long long>(d.index), d.scenario.c_str(), d.actuator.c_str(), d.lam_bar,
        static_cast<long long>(spec.onset_step == env::kNever ? -1 : spec.onset_step),
        static_cast<long long>(d.length), d.cause.c_str(), d.mpe, d.maxpe, d.ep_return,
        o->trace.c_str());
    return 0;
  });
}

}  // namespace hyperrl::cli
