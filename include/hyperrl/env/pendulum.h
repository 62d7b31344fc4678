// Pendulum-v1 (Gymnasium classic_control/pendulum.py) as a VecEnv: the swing-up sanity task for
// PPO. Dynamics, reward, observation, initial-state ranges and the 200-step time limit are gym's
// exactly (state in double, observation and reward in float32 as gym/SB3 store them); only the
// random generator differs (each episode draws from hyperrl::Rng keyed by (seed, episode index)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/vec_env.h"

namespace hyperrl::config {
class Visitor;
}

namespace hyperrl::env {

/// YAML section `pendulum:` (used when run.task = pendulum).
struct PendulumConfig {
  int max_steps = 200;  // time limit, steps (gym's TimeLimit for Pendulum-v1)
  double g = 10.0;      // gravity, m/s² (gym default 10.0)

  void visit(config::Visitor& v);
};

/// One gym Pendulum-v1 step on a single state (th [rad], thdot [rad/s]) with torque `action` [N m]
/// (clipped to ±2). Returns the reward (−cost, float32 as gym's step returns it through SB3).
float pendulum_step(double g, float action, double* th, double* thdot);

/// gym's observation [cos th, sin th, thdot] as float32.
void pendulum_observe(double th, double thdot, float* obs);

/// N independent Pendulum-v1 episodes; obs 3, lam 0, act 1. Single-threaded (a step is ~20 ns/row).
class PendulumVecEnv : public VecEnv {
 public:
  PendulumVecEnv(int num_envs, uint64_t seed, PendulumConfig cfg = {});

  int num_envs() const override { return n_; }
  int obs_dim() const override { return 3; }
  int lam_dim() const override { return 0; }
  int act_dim() const override { return 1; }
  void reset(const StepOutputs& out) override;
  void step(const float* actions, const StepOutputs& out) override;
  std::vector<EpisodeInfo> take_finished() override;
  std::string save_state() const override;
  void load_state(const std::string& blob) override;

 private:
  void start_episode(int row);

  int n_;
  uint64_t seed_;
  PendulumConfig cfg_;
  std::vector<double> th_, thdot_;     // [N] angle (rad, 0 upright) and angular rate (rad/s)
  std::vector<int64_t> t_;             // [N] steps taken in the current episode
  std::vector<double> ep_return_;      // [N] return so far
  std::vector<int64_t> episode_;       // [N] episode index of each row
  int64_t next_episode_ = 0;           // index the next started episode gets
  std::vector<EpisodeInfo> finished_;  // episodes ended since the last take_finished()
};

}  // namespace hyperrl::env
