// The constant task model of the flight env, built once (docs/model.md §2 actuator limits, §3
// noise and Δ_C bounds, §4 virtual vehicle, §6 observation scales, §7 reward weights).
#include "model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hyperrl::env::flight {

FlightModel::FlightModel(const EnvConfig& c, const sim::Aircraft& a, std::size_t rows,
                         std::size_t padded_rows, std::shared_ptr<const PrimitiveTable> p)
    : cfg(c), ac(a), prims(std::move(p)), N(rows), P(padded_rows) {
  if (!prims) prims = std::make_shared<const PrimitiveTable>(ac, cfg.path);
  dryden = DrydenDiscrete::make(cfg.dryden, cfg.path.airspeed_mps, cfg.dt);
  steps_per_episode = cfg.episode_steps();
  train = cfg.mode == "train";
  sparse = cfg.reward.mode == "sparse";
  flutter_centre = cfg.scenario.flutter.observed == "centre";
  path_limit = train ? cfg.termination.path_error_m : HUGE_VAL;
  stall = sim::stall_point(ac);

  const sim::AircraftParams& q = ac.p;
  const CommandLimits lim = command_limits(ac);
  const std::array<double, kActDim> s = action_scales(ac);  // the task spec's action scales
  const bool raw = cfg.reward.rate_units == "raw";
  for (int j = 0; j < 4; ++j) {
    k.lo[j] = lim.lo[j];
    k.hi[j] = lim.hi[j];
    k.s[j] = s[j];
    // ρ_j (Δδ_j / u_j)² = (Δδ_j · √ρ_j / u_j)²
    k.inv_rate[j] = std::sqrt(cfg.reward.rate_weights[j]) * (raw ? 1.0 : 1.0 / s[j]);
    k.inv_cmd[j] = 1.0 / lim.hi[j];
  }
  const RewardConfig& r = cfg.reward;
  k.k3 = r.k3;
  k.k4 = r.k4;
  k.eps = r.margin_eps;
  for (int j = 0; j < 9; ++j) {
    k.k1[j] = r.k1[j];
    k.k2[j] = r.k2[j];
    k.tight[j] = r.tight[j];
    k.loose[j] = r.loose[j];
  }
  k.loose_value = r.loose_value;
  k.input_weight = (r.mode == "dense" || r.sparse_input_terms) ? 1.0 : 0.0;
  k.dt = cfg.dt;
  highpass = HighPass(cfg.dt, kSmoothnessCutoffHz);
  k.V = cfg.path.airspeed_mps;
  if (k.V <= stall.V_stall)
    throw std::invalid_argument("env.path.airspeed_mps " + std::to_string(k.V) +
                                " m/s is not above the aircraft's stall speed " +
                                std::to_string(stall.V_stall) + " m/s");
  if (cfg.elevator_stop_alpha > 0.0) {
    // the stop must leave every reference trim inside the travel (the control margin needs it)
    const double stop = sim::elevator_trimming(ac, cfg.elevator_stop_alpha * stall.alpha);
    double nose_up_ref = HUGE_VAL;
    for (int i = 0; i < prims->size(); ++i)
      nose_up_ref = std::min(nose_up_ref, (*prims)[i].trim.cmd[0]);
    if (!(stop < nose_up_ref))
      throw std::invalid_argument(
          "env.elevator_stop_alpha " + std::to_string(cfg.elevator_stop_alpha) +
          " puts the stop at " + std::to_string(stop) +
          " rad, not beyond the paths' trim elevator " + std::to_string(nose_up_ref) + " rad");
    k.lo[0] = std::max(k.lo[0], stop);
  }
  const ExperimentalConfig& x = cfg.experimental;
  if (x.reward.stall_margin_alpha_rad >= stall.alpha)
    throw std::invalid_argument("env.experimental.reward.stall_margin_alpha_rad " +
                                std::to_string(x.reward.stall_margin_alpha_rad) +
                                " rad is not below the aircraft's stall angle " +
                                std::to_string(stall.alpha) + " rad");
  k.kv = r.stall_margin_weight;
  k.v_stall = stall.V_stall;
  k.inv_v_margin = 1.0 / (k.V - stall.V_stall);
  // m_α = 1 − (α − α_m) / (α_stall − α_m), clipped: the gain 0 leaves m_α = 1 (no α margin)
  k.alpha_m = x.reward.stall_margin_alpha_rad;
  k.inv_alpha_margin = k.alpha_m > 0.0 ? 1.0 / (stall.alpha - k.alpha_m) : 0.0;
  k.load_m = x.reward.stall_margin_load;
  k.inv_load_margin = k.load_m > 0.0 ? 1.0 / (1.0 - k.load_m) : 0.0;
  k.v_stall2 = stall.V_stall * stall.V_stall;
  const ExperimentalConfig::Envelope& env_lim = x.envelope;
  if (env_lim.alpha_limit_rad >= stall.alpha)
    throw std::invalid_argument(
        "env.experimental.envelope.alpha_limit_rad " + std::to_string(env_lim.alpha_limit_rad) +
        " rad is not below the aircraft's stall angle " + std::to_string(stall.alpha) + " rad");
  k.alpha_limit = env_lim.alpha_limit_rad;
  k.alpha_gain = env_lim.alpha_limit_rad > 0.0 ? env_lim.alpha_gain : 0.0;
  const VirtualVehicleConfig& vv = cfg.virtual_vehicle;
  const ExperimentalConfig::VirtualVehicle::Weights w = x.virtual_vehicle.weights();
  k.w_progress = w.progress;
  k.w_clock = w.clock;
  k.w_air = w.air;
  k.ks = vv.k_s;
  k.rmin = cfg.virtual_vehicle.rate_min;
  k.roll_in = x.virtual_vehicle.roll_in_s;
  k.rmax = cfg.virtual_vehicle.rate_max;
  const std::array<double, kObsDim> sc = obs_scales(cfg.obs_scale, ac);
  for (int j = 0; j < kObsDim; ++j) k.inv_obs[j] = 1.0 / sc[j];
  const NoiseConfig& n = cfg.noise;
  const double sig[14] = {n.omega_radps, n.omega_radps, n.omega_radps, n.airspeed_mps, n.phi_rad,
                          n.theta_rad,   n.psi_rad,     n.chi_rad,     n.xy_m,         n.xy_m,
                          n.z_m,         n.f_mps2,      n.f_mps2,      n.f_mps2};
  for (int j = 0; j < 14; ++j) k.sig[j] = n.enabled ? sig[j] : 0.0;
  k.va_filter = n.airspeed_filter_s > 0.0;
  k.va_gain = cfg.dt / (n.airspeed_filter_s + cfg.dt);
  const double dcm[6] = {q.dCX_max, q.dCY_max, q.dCZ_max, q.dCl_max, q.dCm_max, q.dCn_max};
  for (int j = 0; j < 6; ++j) k.dc_max[j] = cfg.delta_c.enabled ? dcm[j] : 0.0;
  departure_steps =
      static_cast<int64_t>(std::ceil(cfg.termination.departure_hold_s / cfg.dt - 1e-9));
}

}  // namespace hyperrl::env::flight
