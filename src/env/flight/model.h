// The constant task model of the flight env (the mjModel of the task): everything built once from
// the env config and the aircraft, read-only while the env steps. The stages read it next to the
// per-row data of data.h. Private to src/env.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "hyperrl/env/command_smoothness.h"
#include "hyperrl/env/dryden.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/path.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::env::flight {

/// Loop-invariant constants of the vector kernels (plain data: each kernel copies it into a local
/// so its values stay in registers).
struct Consts {
  // actuation (docs/model.md §2)
  double lo[4], hi[4];  // command limits [rad, rad, rad, rev/s]
  double s[4];          // action scales: δ_cmd = δ_ref + a ⊙ s
  double inv_rate[4];   // rate-penalty units: √ρ_j / s (scaled) or √ρ_j (raw)
  double inv_cmd[4];    // 1 / command saturation (observation scale)
  // reward (docs/model.md §7)
  double k3, k4, eps;                      // barrier weight, rate weight, barrier margin offset
  double k1[9], k2[9];                     // dense tracking terms k1 exp(−k2 |e|)
  double tight[9], loose[9], loose_value;  // sparse bands
  double input_weight;                     // 1: add the barrier and rate terms, 0: tracking only
  double kv, v_stall, inv_v_margin;  // stall-margin barrier weight, V_stall, 1/(V − V_stall)
  double alpha_m,
      inv_alpha_margin;  // α where m_α starts to fall, 1/(α_stall − α_m) (0: no α margin)
  double load_m, inv_load_margin,  // lift-demand share where m_n starts to fall, 1/(1 − c_m)
      v_stall2;                    // V_stall², m²/s² (inv_load_margin 0: no lift-demand margin)
  // α limiter on the elevator (docs/model.md §2): δE += gain · max(α − limit, 0); gain 0: off
  double alpha_limit, alpha_gain;
  // virtual vehicle (docs/model.md §4)
  double dt, V, ks, rmin, rmax;  // step s, nominal airspeed m/s, gain 1/s, rate limits -
  // dτ/dt = w_progress t̂ᵀv_I / V + w_clock + w_air Ṽ_r / V + k_s e_along / V (docs/model.md §4)
  double w_progress, w_clock, w_air;
  double roll_in;  // path time over which a segment's trim references blend in, s (0: step)
  // observation and noise (docs/model.md §6, §3)
  double inv_obs[kObsDim];  // 1 / scale of each entry
  double sig[14];           // noise σ: ω(3), V, φ, θ, ψ, χ, x, y, z, f(3) (0 with noise off)
  double va_gain;           // airspeed low-pass gain Δt / (τ + Δt) (1: the raw measurement)
  bool va_filter;           // τ > 0
  // Δ_C (docs/model.md §3)
  double dc_max[6];  // walk bound per coefficient (0 with Δ_C off)
};

/// The task model: configuration, airframe, trims, turbulence filters, sizes and Consts.
struct FlightModel {
  EnvConfig cfg;
  sim::Aircraft ac;
  std::shared_ptr<const PrimitiveTable> prims;  // trims of the path primitives
  DrydenDiscrete dryden;                        // the three discretised gust filters
  std::size_t N = 0;                            // rows
  std::size_t P = 0;                            // rows padded to sim::BatchSim::kLanes
  int64_t steps_per_episode = 0;
  bool train = true;            // cfg.mode == "train"
  bool sparse = false;          // cfg.reward.mode == "sparse"
  bool flutter_centre = false;  // cfg.scenario.flutter.observed == "centre"
  double path_limit = 0.0;      // path error that terminates an episode, m (∞ outside training)
  sim::StallPoint stall;        // departure flag: α above stall.alpha, or V_r below stall.V_stall
  int64_t departure_steps = 0;  // steps α must stay above the stall angle to flag a departure
  Consts k{};
  HighPass highpass{0.04, kSmoothnessCutoffHz};  // of the commands' smoothness (§8), at cfg.dt

  FlightModel(const EnvConfig& cfg, const sim::Aircraft& ac, std::size_t rows,
              std::size_t padded_rows, std::shared_ptr<const PrimitiveTable> prims);
};

}  // namespace hyperrl::env::flight
