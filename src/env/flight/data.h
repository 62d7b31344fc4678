// The per-row data of the flight env (the mjData of the task): named structure-of-arrays rows,
// grouped by the stage that writes them. Every array holds P = padded rows (a multiple of
// sim::BatchSim::kLanes) entries, starts on a 64-byte boundary and lives in one buffer allocated
// at construction; a step allocates nothing. The simulator's own arrays (state, commands, wind,
// Δ_C values, failures, outputs) live in sim::BatchSim, not here. Private to src/env.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "hyperrl/env/batch_rng.h"
#include "hyperrl/env/command_smoothness.h"
#include "hyperrl/env/dryden.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/path.h"
#include "hyperrl/env/path_error_stats.h"
#include "hyperrl/env/scenario.h"

namespace hyperrl::env::flight {

/// Why a row's last episode ended.
enum Cause : int32_t {
  kRunning = 0,
  kTimeLimit,
  kPathError,
  kNonfinite,
  kAirspeed,
  kGround,
  kBounds
};

/// Per-episode flight diagnostics of the finite steps (docs/model.md §8): the airspeed and α
/// extremes, the departure flag, the path error split along the reference's axes, the along-path
/// wind, the sums of the along-track error's regression on the along-path ground-speed excess, and
/// the surface commands' smoothness sums.
struct EpisodeDiag {
  double min_va = HUGE_VAL, max_alpha = -HUGE_VAL;
  double max_along = 0, max_cross = 0, max_vert = 0;  // max |component| of p − p_ref, m
  double peak_tail = -HUGE_VAL;                       // max t̂ᵀ w (wind along the path), m/s
  double min_dn = HUGE_VAL;                           // min n_cmd − n_ref, rev/s
  double sx = 0, sy = 0, sxx = 0, sxy = 0;  // x: t̂ᵀṗ − V_nom (m/s), y: e_along (m)
  CommandSmoothness smooth[3];              // of δE, δA, δR
  int64_t n = 0;                            // steps summed
  int64_t alpha_run = 0;                    // consecutive steps with α above stall
  int32_t departed = 0;                     // 1: α above stall long enough, or V_r < V_stall
  int32_t pad = 0;
};

/// Per-row scalar bookkeeping of the episode (plain data, checkpointed as bytes).
struct RowMeta {
  int64_t step = 0;             // steps taken in the episode
  int64_t index = 0;            // episode index in the set
  int64_t started = 0;          // episodes started in this row
  int64_t nonfinite = 0;        // non-finite terminations in this row
  int32_t seg = 0;              // current segment of the row's path
  int32_t cursor = 0;           // flutter hold cursor
  int32_t active = 1;           // 0: the row's set is exhausted (or a padding row)
  int32_t cause = 0;            // Cause of the last ended episode
  PathErrorStats err;           // path errors of the episode's finite steps (MPE, MaxPE)
  double ret = 0;               // episode return
  double delay = 0;             // control delay, s
  int32_t upset = 0;            // the upset the episode started in (0: none; EpisodeInfo::upset)
  int32_t pad_upset = 0;        // -
  int64_t recovered_step = -1;  // the step at which it recovered (-1: not yet, or no upset)
  EpisodeDiag diag;             // flight diagnostics of the episode
  ScenarioSpec spec;            // the episode's failure history
};

/// The per-row arrays of the flight env, declared once, grouped by the stage that writes them:
/// FlightData's members and their binding into the one buffer (whose bytes the checkpoint saves, in
/// this order) are made from it. X(element type, name, [count] or nothing, comment). An element
/// type double or float makes a `T*` per array; DrydenLanes and RngLanes hold their own arrays.
// clang-format off
#define HYPERRL_FLIGHT_DATA(X)                                                                    \
  /* ---- actuation (actuation.cpp) ---- */                                                       \
  X(double, act, [4], "action of this step as given (unclipped), -")                             \
  X(double, cmd, [4], "last applied clipped command [rad, rad, rad, rev/s]")                     \
  X(double, margin, [4], "control margin of cmd, [0, 1]")                                        \
  X(double, r_input, , "barrier + rate part of the step's reward, -")                            \
  X(double, lam, [kLamDim], "λ of the next step (set at events by termination.cpp, reset.cpp)")  \
  /* ---- disturbances (disturbances.cpp; the episode's constants drawn by reset.cpp) ---- */    \
  X(double, wind_steady, [3], "steady wind, NED, m/s")                                           \
  X(DrydenLanes, dryden, , "Dryden filter states and body-axis gusts, m/s")                      \
  X(double, dc_target, [6], "Δ_C walk target, - (the value itself lives in sim.delta_C)")        \
  X(double, dc_step, [6], "Δ_C walk step per Δt, -")                                             \
  X(RngLanes, rng_dryden, , "Dryden stream, 4 words")                                            \
  X(RngLanes, rng_dc, , "Δ_C stream, 4 words")                                                   \
  /* ---- reference: virtual vehicle and current segment (reference.cpp) ---- */                \
  X(double, tau, , "virtual-vehicle path time τ, s")                                             \
  X(double, seg_t0, , "segment start time, s")                                                   \
  X(double, seg_end, , "segment end time, s")                                                    \
  X(double, seg_p0, [3], "segment start point, NED, m")                                          \
  X(double, seg_chi0, , "course at the segment start, rad")                                      \
  X(double, seg_sin0, , "sin of it, -")                                                          \
  X(double, seg_cos0, , "cos of it, -")                                                          \
  X(double, seg_kappa, , "curvature κ, 1/m")                                                     \
  X(double, seg_inv_kappa, , "1/κ (0 on a straight), m")                                         \
  X(double, seg_turn, , "1 on a turn, 0 on a straight")                                          \
  X(double, seg_vh, , "horizontal speed V cos γ, m/s")                                           \
  X(double, seg_vz, , "down speed −V sin γ, m/s")                                                \
  X(double, seg_cos_gamma, , "cos γ, -")                                                         \
  X(double, seg_sin_gamma, , "sin γ, -")                                                         \
  X(double, ref_phi, , "trim roll of the segment, rad")                                          \
  X(double, ref_theta, , "trim pitch, rad")                                                      \
  X(double, ref_omega, [3], "trim body rates [p, q, r], rad/s")                                  \
  X(double, ref_cmd, [4], "trim command [rad, rad, rad, rev/s]")                                 \
  X(double, ref_f, [3], "trim specific force, body axes, m/s^2")                                 \
  X(double, ref_chi_psi, , "trim course minus heading χ − ψ, rad")                               \
  X(double, p_ref, [3], "reference point at τ, NED, m")                                          \
  X(double, chi_ref, , "reference course at τ, rad")                                             \
  X(double, tangent, [3], "unit path tangent at τ, NED, -")                                      \
  /* ---- reward (reward.cpp) ---- */                                                             \
  X(double, path_error, , "‖p − p_ref‖, m")                                                      \
  X(double, e_along, , "t̂ᵀ(p − p_ref), m")                                                     \
  X(double, course, , "true course χ = atan2(v_E, v_N), rad")                                    \
  X(double, reward, , "reward of the last step, -")                                              \
  /* ---- observation (observe.cpp) ---- */                                                       \
  X(float, obs, [kObsDim], "current observation entry j, scaled and clipped, -")                 \
  X(double, va_meas, , "airspeed of that observation (V_r + noise, low-passed if set), m/s")     \
  X(RngLanes, rng_noise, , "measurement-noise stream, 4 words")
// clang-format on

/// A member of HYPERRL_FLIGHT_DATA: a pointer to P elements, or a lane struct as it is.
template <class T>
struct DataMember {
  using type = T*;
};
template <>
struct DataMember<DrydenLanes> {
  using type = DrydenLanes;
};
template <>
struct DataMember<RngLanes> {
  using type = RngLanes;
};

struct FlightData {
#define HYPERRL_X(T, name, count, comment) DataMember<T>::type name count;
  HYPERRL_FLIGHT_DATA(HYPERRL_X)
#undef HYPERRL_X

  // ---- per-row records (reset.cpp, termination.cpp) -------------------------------------------
  EpisodeSet set;                        // the episodes reset() starts
  std::vector<RowMeta> meta;             // [P]
  std::vector<Path> paths;               // [P] the rows' reference paths
  std::vector<EpisodeInfo> pending;      // [N] summary of the episode that just ended
  std::vector<uint8_t> has_pending;      // [N] 1: pending[i] is new
  std::vector<RowSnapshot> final_snaps;  // [N] last step of that episode (when captured)

  /// Binds every array into one zeroed buffer of P rows.
  explicit FlightData(std::size_t P);
  FlightData(const FlightData&) = delete;
  FlightData& operator=(const FlightData&) = delete;

  /// The buffer that holds every array above (for checkpoints).
  char* bytes() { return buf_.get(); }
  const char* bytes() const { return buf_.get(); }
  std::size_t size_bytes() const { return size_; }

 private:
  template <class Take>
  void bind(Take&& take);
  struct Free {
    void operator()(char* p) const;
  };
  std::unique_ptr<char, Free> buf_;
  std::size_t size_ = 0;
};

}  // namespace hyperrl::env::flight
