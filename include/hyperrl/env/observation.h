// The 34-entry observation (docs/model.md §6 Observation; paper §III-D) and the failure vector λ:
// the index of each entry and its fixed scale (entry / scale, clipped to [-1, 1]), the action
// scales, plus the control margin. Names and the whole layout: env/task_spec.h.
#pragma once

#include <array>

#include "hyperrl/env/env_config.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::env {

constexpr int kObsDim = 34;
constexpr int kLamDim = 6;
constexpr int kActDim = 4;

/// Observation layout (docs/model.md §6 order). Errors are measured − reference.
// clang-format off
enum ObsIndex : int {
  kObsP = 0, kObsQ, kObsR,             // body-rate error, / obs_scale.omega_radps
  kObsVa,                              // airspeed error, / airspeed_mps
  kObsPhi, kObsTheta, kObsPsi,         // Euler error (ψ wrapped), / phi/theta/psi_rad
  kObsXb, kObsYb, kObsZb,              // R_Ibᵀ(p − p_ref), / pos_body_m
  kObsFx, kObsFy, kObsFz,              // specific-force error, / f_mps2
  kObsRefE, kObsRefA, kObsRefR, kObsRefN,      // δ_ref^cmd, / (δE_sat, δA_sat, δR_sat, n_max)
  kObsPrevE, kObsPrevA, kObsPrevR, kObsPrevN,  // δ_{k−1}^cmd, same scales
  kObsMarginE, kObsMarginA, kObsMarginR, kObsMarginN,  // control margin m, unscaled
  kObsKappa, kObsGamma,                // current segment, / kappa_inv_m, gamma_rad
  kObsXn, kObsYn, kObsZn,              // p − p_ref (NED), / pos_ned_m
  kObsSinChi, kObsCosChi,              // sin χ, cos χ
  kObsSinChiErr, kObsCosChiErr,        // sin(χ − χ_ref), cos(χ − χ_ref)
};
// clang-format on

/// Failure-vector layout (docs/model.md §2 Actuators, failures and trim).
enum LamIndex : int { kLamFailAr = 0, kLamValAr, kLamFailAl, kLamValAl, kLamFailR, kLamValR };
/// The surfaces that can fail, in λ's order (0 right aileron, 1 left aileron, 2 rudder), and the
/// entries of surface f: its failure flag and its stuck value.
constexpr int kFailableSurfaces = 3;
constexpr int lam_fail(int f) { return kLamFailAr + 2 * f; }
constexpr int lam_val(int f) { return kLamValAr + 2 * f; }
static_assert(lam_val(kFailableSurfaces - 1) == kLamValR && kLamValR + 1 == kLamDim,
              "λ holds (flag, value) per failable surface");

/// The scale each entry is divided by before clipping (commands use the aircraft's limits).
std::array<double, kObsDim> obs_scales(const ObsScaleConfig& s, const sim::Aircraft& ac);

/// The env's command limits [lo, hi] per channel (dE, dA, dR: ±saturation, rad; n: the propeller
/// fit's valid band [max(n_min, n_valid_min), n_max], rev/s); δ_cmd is clipped to them.
struct CommandLimits {
  std::array<double, kActDim> lo, hi;
};
CommandLimits command_limits(const sim::Aircraft& ac);

/// The action scales s = (δE_sat, δA_sat, δR_sat, (n_hi − n_lo)/2): δ_cmd = δ_ref + clip(a, -1, 1)
/// ⊙ s; the throttle's is half its valid band (n_max/2 when n_valid_min = 0).
std::array<double, kActDim> action_scales(const sim::Aircraft& ac);

/// Control margin of one channel with limits [lo, hi] and reference u_ref ∈ (lo, hi):
/// min(max(0, (hi − u)/(hi − u_ref)), max(0, (u − lo)/(u_ref − lo))): 1 at u = u_ref, 0 at a limit.
/// The env's actuation kernel calls it inside an `omp simd` loop (always inlined, branch-free);
/// a NaN command gives a NaN margin.
inline __attribute__((always_inline)) double control_margin(double u, double u_ref, double lo,
                                                            double hi) {
  const double a = (hi - u) / (hi - u_ref), b = (u - lo) / (u_ref - lo);
  const double pa = 0.0 > a ? 0.0 : a, pb = 0.0 > b ? 0.0 : b;
  return pa < pb ? pa : pb;
}

}  // namespace hyperrl::env
