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

/// The observation, declared once (docs/model.md §6 order): each entry's index constant, its name
/// (trace columns, export metadata) and the scale it is divided by before clipping, an expression
/// of the env's obs_scale config `s` and the aircraft `ac`. ObsIndex, obs_names() and obs_scales()
/// are made from it. Errors are measured − reference. X(index, name, scale).
// clang-format off
#define HYPERRL_FLIGHT_OBSERVATION(X)                                                              \
  X(kObsP, "err_p", s.omega_radps)          /* body-rate error */                                \
  X(kObsQ, "err_q", s.omega_radps)                                                                \
  X(kObsR, "err_r", s.omega_radps)                                                                \
  X(kObsVa, "err_va", s.airspeed_mps)       /* airspeed error */                                 \
  X(kObsPhi, "err_phi", s.phi_rad)          /* Euler-angle error (ψ wrapped) */                  \
  X(kObsTheta, "err_theta", s.theta_rad)                                                          \
  X(kObsPsi, "err_psi", s.psi_rad)                                                                \
  X(kObsXb, "err_xb", s.pos_body_m)         /* R_Ibᵀ(p − p_ref) */                              \
  X(kObsYb, "err_yb", s.pos_body_m)                                                               \
  X(kObsZb, "err_zb", s.pos_body_m)                                                               \
  X(kObsFx, "err_fx", s.f_mps2)             /* specific-force error */                           \
  X(kObsFy, "err_fy", s.f_mps2)                                                                   \
  X(kObsFz, "err_fz", s.f_mps2)                                                                   \
  X(kObsRefE, "ref_dE", ac.p.dE_max)        /* δ_ref^cmd, over the command limits */             \
  X(kObsRefA, "ref_dA", ac.p.dA_max)                                                              \
  X(kObsRefR, "ref_dR", ac.p.dR_max)                                                              \
  X(kObsRefN, "ref_n", ac.p.n_max)                                                                \
  X(kObsPrevE, "prev_dE", ac.p.dE_max)      /* δ_{k−1}^cmd, the same scales */                   \
  X(kObsPrevA, "prev_dA", ac.p.dA_max)                                                            \
  X(kObsPrevR, "prev_dR", ac.p.dR_max)                                                            \
  X(kObsPrevN, "prev_n", ac.p.n_max)                                                              \
  X(kObsMarginE, "margin_dE", 1.0)          /* control margin m, unscaled */                     \
  X(kObsMarginA, "margin_dA", 1.0)                                                                \
  X(kObsMarginR, "margin_dR", 1.0)                                                                \
  X(kObsMarginN, "margin_n", 1.0)                                                                 \
  X(kObsKappa, "kappa", s.kappa_inv_m)      /* current segment's curvature */                    \
  X(kObsGamma, "gamma", s.gamma_rad)        /* and flight-path angle */                          \
  X(kObsXn, "err_xn", s.pos_ned_m)          /* p − p_ref (NED) */                                \
  X(kObsYn, "err_yn", s.pos_ned_m)                                                                \
  X(kObsZn, "err_zn", s.pos_ned_m)                                                                \
  X(kObsSinChi, "sin_chi", 1.0)             /* sin χ, cos χ */                                   \
  X(kObsCosChi, "cos_chi", 1.0)                                                                   \
  X(kObsSinChiErr, "sin_chi_err", 1.0)      /* sin(χ − χ_ref), cos(χ − χ_ref) */                 \
  X(kObsCosChiErr, "cos_chi_err", 1.0)
// clang-format on

/// Observation layout: the index of every entry of HYPERRL_FLIGHT_OBSERVATION.
enum ObsIndex : int {
#define HYPERRL_X(index, name, scale) index,
  HYPERRL_FLIGHT_OBSERVATION(HYPERRL_X)
#undef HYPERRL_X
      kObsEntries
};
static_assert(kObsEntries == kObsDim, "the observation table has kObsDim entries");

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
