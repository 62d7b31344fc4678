// The batched-environment interface that PPO drives (EnvPool style): the environment writes its
// rows into buffers it does not own. The rl layer allocates them as float32 torch tensors once and
// passes their data pointers, so nothing is allocated per step. Plain C++: no torch here.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/env/episode_set.h"

namespace hyperrl::env {

/// Where one reset/step writes. Row-major [num_envs, dim]; any pointer may be null if unused
/// (final_obs/final_lam only need filling for rows that ended this step).
struct StepOutputs {
  float* obs = nullptr;           // [N, obs_dim] observation after the step (after auto-reset)
  float* lam = nullptr;           // [N, lam_dim] failure vector after the step (after auto-reset)
  float* reward = nullptr;        // [N]
  uint8_t* terminated = nullptr;  // [N] 1: episode ended, no bootstrap
  uint8_t* truncated = nullptr;   // [N] 1: time limit, bootstrap from final_obs
  float* final_obs = nullptr;     // [N, obs_dim] last observation of rows that ended (before reset)
  float* final_lam = nullptr;     // [N, lam_dim] its failure vector
};

/// The summary of a finished episode, declared once: its fields are the members of EpisodeInfo
/// (and so of eval::EpisodeRecord), the checkpoint's episode record (in this order), the Python
/// episode dict's keys and, with the diagnostics below, the per-episode CSV's columns. Adding a
/// field here, with its computation, is the whole change. X(type, name, initial value).
#define HYPERRL_EPISODE_FIELDS(X)                                                            \
  X(int64_t, row, 0)        /* env row it ran in */                                          \
  X(int64_t, index, 0)      /* episode index (the key of its random stream) */               \
  X(double, ep_return, 0.0) /* undiscounted sum of rewards (Python: "return") */             \
  X(int64_t, length, 0)     /* steps */                                                      \
  X(double, mpe, 0.0)       /* mean path error, m (NaN where the task has no path) */        \
  X(double, maxpe, 0.0)     /* max path error, m (NaN where the task has no path) */         \
  X(std::string, cause,                                                                      \
    "") /* "time_limit", "path_error", "nonfinite", "airspeed", "bounds", ... */             \
  X(std::string, scenario, "") /* "nominal", "stuck_start", "stuck_onset", "flutter", ... */ \
  X(std::string, actuator, "") /* "none", "right_aileron", "left_aileron", "rudder" */       \
  X(double, lam_bar, 0.0)      /* stuck value (or flutter centre), fraction of saturation */ \
  X(bool, departed, false)     /* α above the stall angle for the hold time, or V_r < V_stall */

/// The flight diagnostics of an episode (docs/model.md §8): fields of the summary as the ones
/// above, each a double, NaN where the task has no aircraft or the episode had no finite step; the
/// per-episode CSV's columns after `departed,length`, in this order. X(name).
#define HYPERRL_EPISODE_DIAGNOSTICS(X)                                                            \
  X(min_airspeed)  /* min V_r, m/s */                                                             \
  X(max_alpha)     /* max α, rad */                                                              \
  X(max_along)     /* max |t̂ᵀ(p − p_ref)|: along-track part of the path error, m */         \
  X(max_cross)     /* max |horizontal normal component|: cross-track part, m */                   \
  X(max_vertical)  /* max |third-axis component|: vertical part, m */                             \
  X(peak_tailwind) /* max t̂ᵀ w: wind along the path (steady + gust), m/s */                   \
  X(min_throttle)  /* min n_cmd − n_ref: the deepest throttle cut below trim, rev/s */          \
  X(along_slope)   /* regression slope of e_along on t̂ᵀṗ − V_nom over the steps, s */     \
  X(mean_excess)   /* mean t̂ᵀṗ − V_nom: along-path ground speed above nominal, m/s */     \
  X(mean_along)    /* mean e_along, m */                                                          \
  X(delay_s)       /* the episode's control delay d, s (docs/model.md §2) */                     \
  X(rate_rms_e)    /* RMS step-to-step rate of the elevator command, rad/s */                     \
  X(rate_rms_a)    /* of the aileron command, rad/s */                                            \
  X(rate_rms_r)    /* of the rudder command, rad/s */                                             \
  X(hf_share_e)    /* share of the elevator command's variance above 2 Hz, - */                   \
  X(hf_share_a)    /* of the aileron command's, - */                                              \
  X(hf_share_r)    /* of the rudder command's, - */                                               \
  X(upset)         /* the upset it started in: 0 none, 1 bank, 2 nose-high and slow, 3 stalled */ \
  X(recovery_s)    /* time until it recovered from the upset, s (NaN: none, or not recovered) */

/// Summary of one finished episode (HYPERRL_EPISODE_FIELDS, then the diagnostics).
struct EpisodeInfo {
#define HYPERRL_X(type, name, init) type name = init;
  HYPERRL_EPISODE_FIELDS(HYPERRL_X)
#undef HYPERRL_X
#define HYPERRL_X(name) double name = NAN;
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
};

/// Calls f(name, field) for every field of `e` (an EpisodeInfo, const or not) in declaration
/// order: the one list the checkpoint's episode record and the Python episode dict are made of.
template <class Episode, class F>
void each_episode_field(Episode& e, F&& f) {
#define HYPERRL_X(type, name, init) f(#name, e.name);
  HYPERRL_EPISODE_FIELDS(HYPERRL_X)
#undef HYPERRL_X
#define HYPERRL_X(name) f(#name, e.name);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
}

/// True for the causes that end a diverged episode: a non-finite state, an airspeed out of range,
/// or an absurd finite state (`bounds`). Its MPE/MaxPE are over its finite steps (NaN with none);
/// tables count it apart and best-checkpoint selection ranks it last.
inline bool is_divergence(const std::string& cause) {
  return cause == "nonfinite" || cause == "airspeed" || cause == "bounds";
}

/// One array a task's rows exchange with the learner (EnvPool's spec): its shape [dim] per row, its
/// dtype, the names of its entries, their bounds and their scales.
struct ArraySpec {
  int dim = 0;                     // entries per row; 0: the task has none (λ of Pendulum)
  std::string dtype = "float32";   // of the buffers the env writes or reads
  std::vector<std::string> names;  // [dim]
  std::vector<double> low, high;   // [dim]: what the env writes (obs, λ), or clips the actions to
  std::vector<double> scale;       // [dim] obs: raw / scale is the entry; act: the physical step
                                   // per unit action (s); 1 where the task has none
};

/// What a task's rows exchange with the learner: the observation, the optional conditioning vector
/// λ (the hypernetwork's input; dim 0: none) and the action, and the per-episode info it reports:
/// the names of the diagnostics of EpisodeInfo it fills (the others stay NaN).
struct EnvSpec {
  std::string task;  // "flight", "pendulum", ...
  ArraySpec obs, lam, act;
  std::vector<std::string> info;
};

/// N environments stepped together. step() takes actions [N, act_dim] as sampled (unclipped);
/// the environment clips them to its action space. Ended rows auto-reset: row r runs episodes
/// first + r + jN (j = 0, 1, ...) of its EpisodeSet; a bounded set's rows stop (write zeros) once
/// their episodes are done.
class VecEnv {
 public:
  virtual ~VecEnv() = default;
  virtual int num_envs() const = 0;
  /// The task's arrays and info (the same for every row and every step).
  virtual const EnvSpec& spec() const = 0;
  int obs_dim() const { return spec().obs.dim; }
  int lam_dim() const { return spec().lam.dim; }  // 0 for tasks without a failure vector
  int act_dim() const { return spec().act.dim; }
  /// Starts every row's first episode and writes obs/lam.
  virtual void reset(const StepOutputs& out) = 0;
  /// Advances every row by one control step.
  virtual void step(const float* actions, const StepOutputs& out) = 0;
  /// Episodes finished since the last call, in the order they ended (row order within a step).
  virtual std::vector<EpisodeInfo> take_finished() = 0;
  /// The episodes the next reset() starts.
  virtual void set_episodes(const EpisodeSet& set) = 0;
  virtual const EpisodeSet& episodes() const = 0;
  /// True once every row has run all its episodes (never for an unbounded set).
  virtual bool all_done() const = 0;
  /// Episodes ended because the state or outputs went non-finite, since the last reset().
  virtual int64_t nonfinite_resets() const = 0;
  /// The task's score of a finished episode, higher is better: training keeps the weights with the
  /// best mean score on its validation set. The return unless the task says otherwise.
  virtual double score(const EpisodeInfo& e) const { return e.ep_return; }
  /// Everything needed to continue bit-exactly (for checkpoints), as an opaque byte string.
  virtual std::string save_state() const = 0;
  virtual void load_state(const std::string& blob) = 0;
};

}  // namespace hyperrl::env
