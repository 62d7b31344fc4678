// The batched path-following environment (docs/model.md §4–§8): N CZ-150 aircraft on seeded
// lemniscate-like paths with wind, Dryden gusts, measurement noise, Δ_C perturbations, control
// delay and actuator failures; observation [N,34], λ [N,6], reward and done flags written straight
// into the caller's float buffers. Worker threads own kLanes-aligned row slices; a step allocates
// nothing. The stages live in src/env/flight/, one file each.
//
// Step k of a row (the order every row follows):
//   1. actuation: a = clip(action, −1, 1); δ_cmd = clip(δ_ref(τ_k) + a ⊙ s, limits); control
//      margins, barrier and rate terms (docs/model.md §2, §7);
//   2. disturbances: wind = steady + R_Ib gust (docs/model.md §3);
//   3. RK4 over Δt (previous command for the delay d, then δ_cmd), failure λ(k) applied;
//   4. disturbances: Dryden and Δ_C advance (fixed draws);
//   5. reference: τ_{k+1} = τ_k + Δt clip(1 + k_s e_along,k / V_nom, r_min, r_max), segment
//      change, the reference at τ_{k+1} (docs/model.md §4);
//   6. reward on the true state (§7), then noisy measurements and the observation (§6);
//   7. termination checks; ended rows write final_obs, report an EpisodeInfo and start their next
//      episode (§8, §5).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/path.h"
#include "hyperrl/env/scenario.h"
#include "hyperrl/env/vec_env.h"
#include "hyperrl/sim/batch.h"

namespace hyperrl::env {

/// Construction choices that are not part of the config file.
struct FlightEnvOptions {
  int num_envs = 1;            // rows N
  int threads = 1;             // workers when `pool` is null (the env then owns its pool)
  ThreadPool* pool = nullptr;  // shared pool (not owned); its size sets the slices
  /// The episodes reset() starts (the training stream of seed 1 unless told otherwise).
  EpisodeSet episodes;
  std::shared_ptr<const PrimitiveTable> primitives;  // reuse trims solved elsewhere (optional)
};

/// Everything about one row at the current step (for traces; not for the hot loop).
struct RowSnapshot {
  bool active = true;      // false: the row's episode set is exhausted
  int64_t episode = 0;     // episode index
  int64_t step = 0;        // steps taken in this episode
  double time_s = 0;       // step · dt, s
  double tau_s = 0;        // virtual-vehicle path time, s
  sim::StateVector x{};    // true 17-state
  sim::Command cmd{};      // last applied (clipped) command [rad, rad, rad, rev/s]
  sim::Command cmd_ref{};  // trim command of the reference segment
  double airspeed = 0, alpha = 0, beta = 0;                     // m/s, rad, rad
  sim::Vec3 f_body{};                                           // specific force, m/s^2
  sim::Vec3 v_ned{};                                            // inertial velocity, m/s
  double chi = 0;                                               // course, rad
  sim::Vec3 p_ref{};                                            // reference position (NED), m
  double chi_ref = 0, psi_ref = 0, phi_ref = 0, theta_ref = 0;  // rad
  sim::Vec3 omega_ref{};                                        // rad/s
  double kappa = 0, gamma = 0;                                  // reference segment, 1/m, rad
  int segment = 0;                                              // segment index in the row's path
  double path_error = 0;                                        // ‖p − p_ref(τ)‖, m
  double e_along = 0;                                           // t̂ᵀ(p − p_ref), m
  std::array<double, kLamDim> lam{};                            // λ of the next step
  sim::Vec3 wind_steady{};                                      // NED, m/s
  sim::Vec3 gust_body{};                                        // Dryden gust, body axes, m/s
  sim::CoeffVector delta_C{};                                   // Δ_C of the next step, -
  double delay = 0;                                             // control delay, s
  double reward = 0;                                            // reward of the last step
  std::array<float, kObsDim> obs{};  // current observation (as written to the tensors)
};

/// The memory of one row: its data arrays, path, records and simulator state. Measured with
/// `hyperrl bench env --envs N --steps 10` at N = 1024 and 65536 (peak RSS difference / rows, 5.8
/// KiB; commit b51e455); rounded up.
inline constexpr double kFlightRowBytes = 6.0 * 1024;

/// Wall time per phase of step() on worker 0, s (profiling only).
struct StepProfile {
  double act = 0, sim = 0, disturb = 0, reference = 0, obs = 0, finish = 0, total = 0;
  int64_t steps = 0;
};

class FlightVecEnv final : public VecEnv {
 public:
  FlightVecEnv(const EnvConfig& cfg, const sim::Aircraft& aircraft, const FlightEnvOptions& opt);
  /// Loads cfg.aircraft (a relative path: the working directory, then the source tree).
  FlightVecEnv(const EnvConfig& cfg, const FlightEnvOptions& opt);
  ~FlightVecEnv() override;
  FlightVecEnv(const FlightVecEnv&) = delete;
  FlightVecEnv& operator=(const FlightVecEnv&) = delete;

  int num_envs() const override;
  /// The flight task's spec (env_spec(flight_task_spec(cfg, aircraft))).
  const EnvSpec& spec() const override;
  void reset(const StepOutputs& out) override;
  void step(const float* actions, const StepOutputs& out) override;
  std::vector<EpisodeInfo> take_finished() override;
  std::string save_state() const override;
  void load_state(const std::string& blob) override;

  /// Starts the next episode of each row where mask[row] is nonzero (the one it was flying is
  /// abandoned: not reported, not counted) and writes those rows' outputs, as reset() does for all.
  void reset_rows(const uint8_t* mask, const StepOutputs& out);
  /// The first index after every episode this env has started (where a continued stream begins).
  int64_t next_unstarted() const;

  void set_episodes(const EpisodeSet& set) override;
  const EpisodeSet& episodes() const override;
  bool all_done() const override;
  /// Rows terminated because their state or outputs went non-finite (sim/nonfinite_resets).
  int64_t nonfinite_resets() const override;
  /// −MaxPE: validation keeps the weights that fly the set with the smallest mean MaxPE. A
  /// diverged episode (non-finite state, airspeed out of range) scores −∞, never its MaxPE over
  /// the finite steps (0 when it diverged at once), so a diverging network is never the best.
  double score(const EpisodeInfo& e) const override {
    return is_divergence(e.cause) ? -HUGE_VAL : -e.maxpe;
  }

  // ---- evaluation support ------------------------------------------------------------------
  /// False once row `row` has run every episode of its set (its outputs are then zero).
  bool row_active(int row) const;
  RowSnapshot snapshot(int row) const;
  /// Keeps, for every row, the snapshot of the last step of the episode that ended there (taken
  /// before the auto-reset), so traces include the final step. Off by default (costs a copy per
  /// end).
  void set_capture_final(bool on);
  /// The last step of the episode that most recently ended in `row` (needs set_capture_final).
  const RowSnapshot& final_snapshot(int row) const;
  const ScenarioSpec& scenario(int row) const;
  const Path& path(int row) const;
  int64_t episode_index(int row) const;

  const EnvConfig& config() const;
  const sim::Aircraft& aircraft() const;
  const std::shared_ptr<const PrimitiveTable>& primitives() const;
  const sim::BatchSim& batch() const;

  void set_profiling(bool on);
  StepProfile profile() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hyperrl::env
