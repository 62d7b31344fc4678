// The episode runner and step buffers on Pendulum-v1: bounded sets end, episodes come back ordered
// by index, the batch size does not change them, and the seed of the set does.
#include "hyperrl/env/episode_runner.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "hyperrl/core/error.h"
#include "hyperrl/env/pendulum.h"

using namespace hyperrl::env;

namespace {

// A deterministic, state-dependent policy: torque −2 thdot (damping).
void damp(const float* obs, const float* lam, int n, float* act) {
  CHECK(lam == nullptr);
  for (int i = 0; i < n; ++i) act[i] = -2.0f * obs[3 * i + 2];
}

}  // namespace

TEST_CASE("step buffers are sized from the env's dims; no lam for a task without one", "[unit]") {
  PendulumVecEnv env(5, 1);
  StepBuffers b(env);
  CHECK(b.obs.size() == 15);
  CHECK(b.act.size() == 5);
  CHECK(b.reward.size() == 5);
  CHECK(b.final_obs.size() == 15);
  const StepOutputs out = b.outputs();
  CHECK(out.lam == nullptr);
  CHECK(out.final_lam == nullptr);
  CHECK(out.obs == b.obs.data());
}

TEST_CASE("a bounded set flies every episode once, ordered by index, whatever the row count",
          "[unit]") {
  PendulumConfig cfg;
  cfg.max_steps = 20;
  const EpisodeSet set{Protocol::kStatic, 77, 5, 7};
  PendulumVecEnv three(3, 1, cfg), seven(7, 1, cfg);
  int64_t steps = -1, ended = 0;
  const auto observe = [&](int64_t t, const std::vector<EpisodeInfo>& e) {
    steps = t;
    ended += static_cast<int64_t>(e.size());
  };
  const auto a = run_episodes(three, set, damp, observe);
  CHECK(three.all_done());
  CHECK(steps == 3 * cfg.max_steps);  // rows 0..2 run 3, 2 and 2 episodes back to back
  CHECK(ended == 7);
  const auto b = run_episodes(seven, set, damp);
  REQUIRE(a.size() == 7);
  REQUIRE(b.size() == 7);
  for (int k = 0; k < 7; ++k) {
    CHECK(a[k].index == 5 + k);
    CHECK(a[k].row == k % 3);
    CHECK(b[k].index == 5 + k);
    CHECK(a[k].ep_return == b[k].ep_return);
    CHECK(a[k].length == cfg.max_steps);
    CHECK(std::isnan(a[k].mpe));
  }
  // Another seed gives other episodes; an unbounded set is refused.
  const auto c = run_episodes(seven, EpisodeSet{Protocol::kStatic, 78, 5, 7}, damp);
  CHECK(c[0].ep_return != a[0].ep_return);
  CHECK_THROWS_AS(run_episodes(seven, EpisodeSet{Protocol::kTrain, 1, 0, -1}, damp),
                  hyperrl::Error);
}

TEST_CASE("Pendulum rows of a finished bounded set write zeros and report nothing", "[unit]") {
  PendulumConfig cfg;
  cfg.max_steps = 4;
  PendulumVecEnv env(2, 1, cfg);
  env.set_episodes(EpisodeSet{Protocol::kStatic, 3, 0, 1});  // only row 0 has an episode
  StepBuffers b(env);
  env.reset(b.outputs());
  CHECK_FALSE(env.all_done());
  CHECK(b.obs[3] == 0.0f);
  for (int t = 0; t < 4; ++t) env.step(b.act.data(), b.outputs());
  CHECK(env.all_done());
  CHECK(env.take_finished().size() == 1);
  env.step(b.act.data(), b.outputs());
  CHECK(env.take_finished().empty());
  CHECK(b.obs[0] == 0.0f);
  CHECK(b.reward[0] == 0.0f);
}
