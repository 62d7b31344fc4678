// The deterministic episode loop over a bounded episode set.
#include "hyperrl/env/episode_runner.h"

#include <algorithm>

#include "hyperrl/core/error.h"

namespace hyperrl::env {

StepBuffers::StepBuffers(int rows_, int obs_dim_, int lam_dim_, int act_dim_)
    : rows(rows_), obs_dim(obs_dim_), lam_dim(lam_dim_), act_dim(act_dim_) {
  const std::size_t n = static_cast<std::size_t>(rows);
  obs.assign(n * obs_dim, 0.0f);
  lam.assign(n * lam_dim, 0.0f);
  act.assign(n * act_dim, 0.0f);
  reward.assign(n, 0.0f);
  terminated.assign(n, 0);
  truncated.assign(n, 0);
  final_obs.assign(obs.size(), 0.0f);
  final_lam.assign(lam.size(), 0.0f);
}

StepBuffers::StepBuffers(const VecEnv& env)
    : StepBuffers(env.num_envs(), env.obs_dim(), env.lam_dim(), env.act_dim()) {}

StepOutputs StepBuffers::outputs() {
  return {obs.data(),
          lam_or_null(),
          reward.data(),
          terminated.data(),
          truncated.data(),
          final_obs.data(),
          final_lam.empty() ? nullptr : final_lam.data()};
}

std::vector<EpisodeInfo> run_episodes(VecEnv& env, const EpisodeSet& set, const PolicyFn& policy,
                                      const StepObserver& observe, const StartFn& start) {
  if (!set.bounded()) throw Error("run_episodes: the set is unbounded: " + set.describe());
  StepBuffers b(env);
  const StepOutputs out = b.outputs();
  env.set_episodes(set);
  env.reset(out);
  std::vector<EpisodeInfo> done;
  done.reserve(static_cast<std::size_t>(set.count));
  if (observe) observe(0, done);
  std::vector<uint8_t> first(static_cast<std::size_t>(b.rows), 1);
  for (int64_t t = 1; !env.all_done(); ++t) {
    if (start) start(first.data(), b.rows);
    policy(b.obs.data(), b.lam_or_null(), b.rows, b.act.data());
    env.step(b.act.data(), out);
    for (int i = 0; i < b.rows; ++i)
      first[static_cast<std::size_t>(i)] =
          b.terminated[static_cast<std::size_t>(i)] | b.truncated[static_cast<std::size_t>(i)];
    const std::vector<EpisodeInfo> ended = env.take_finished();
    if (observe) observe(t, ended);
    done.insert(done.end(), ended.begin(), ended.end());
  }
  std::sort(done.begin(), done.end(),
            [](const EpisodeInfo& a, const EpisodeInfo& c) { return a.index < c.index; });
  if (static_cast<int64_t>(done.size()) != set.count)
    throw Error("run_episodes: expected " + std::to_string(set.count) + " episodes of " +
                set.describe() + ", got " + std::to_string(done.size()));
  return done;
}

}  // namespace hyperrl::env
