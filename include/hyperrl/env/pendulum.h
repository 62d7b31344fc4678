// Pendulum-v1 (Gymnasium classic_control/pendulum.py) as a VecEnv: the swing-up sanity task for
// PPO. Dynamics, reward, observation, initial-state ranges and the 200-step time limit are gym's
// exactly (state in double, observation and reward in float32 as gym/SB3 store them); only the
// random generator differs (each episode draws from hyperrl::Rng keyed by (seed, episode index)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/pendulum_config.h"
#include "hyperrl/env/vec_env.h"

namespace hyperrl::env {

/// One gym Pendulum-v1 step on a single state (th [rad], thdot [rad/s]) with torque `action` [N m]
/// (clipped to ±2). Returns the reward (−cost, float32 as gym's step returns it through SB3).
float pendulum_step(double g, float action, double* th, double* thdot);

/// gym's observation [cos th, sin th, thdot] as float32.
void pendulum_observe(double th, double thdot, float* obs);

/// The task's spec: obs [cos θ, sin θ, θ̇] in [-1, 1]², [-8, 8] rad/s; no λ; the torque in
/// [-2, 2] N m; no info.
const EnvSpec& pendulum_spec();

/// N independent Pendulum-v1 episodes; obs 3, lam 0, act 1. Single-threaded (a step is ~20 ns/row).
/// Every episode of a set has the same distribution (the protocol is not used); the seed and the
/// index key it. All episodes last max_steps, so row r's j-th episode is first + r + jN.
class PendulumVecEnv : public VecEnv {
 public:
  /// Runs the unbounded training stream of `seed` (set_episodes chooses another set).
  PendulumVecEnv(int num_envs, uint64_t seed, PendulumConfig cfg = {});

  int num_envs() const override { return n_; }
  const EnvSpec& spec() const override { return pendulum_spec(); }
  void reset(const StepOutputs& out) override;
  void step(const float* actions, const StepOutputs& out) override;
  std::vector<EpisodeInfo> take_finished() override;
  void set_episodes(const EpisodeSet& set) override { set_ = set; }
  const EpisodeSet& episodes() const override { return set_; }
  bool all_done() const override;
  int64_t nonfinite_resets() const override { return 0; }  // the state is clipped: always finite
  std::string save_state() const override;
  void load_state(const std::string& blob) override;

 private:
  void start_episode(int row);
  void write_obs(int row, float* obs) const;

  int n_;
  EpisodeSet set_;
  PendulumConfig cfg_;
  std::vector<double> th_, thdot_;     // [N] angle (rad, 0 upright) and angular rate (rad/s)
  std::vector<int64_t> t_;             // [N] steps taken in the current episode
  std::vector<double> ep_return_;      // [N] return so far
  std::vector<int64_t> episode_;       // [N] episode index of each row
  std::vector<int64_t> started_;       // [N] episodes started in each row
  std::vector<uint8_t> active_;        // [N] 0 once the row has run all its episodes
  std::vector<EpisodeInfo> finished_;  // episodes ended since the last take_finished()
};

}  // namespace hyperrl::env
