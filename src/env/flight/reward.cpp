// Reward stage (docs/model.md §7 Reward), on the true state: the path error ‖p − p_ref‖, the
// along-track error t̂ᵀ(p − p_ref) the virtual vehicle regulates, and nine tracking terms (body
// rates, roll, pitch, course, and the position error in body axes R_Ibᵀ(p − p_ref)), dense
// k1 exp(−k2 |e|) or sparse bands, plus the barrier and rate terms of the actuation stage and the
// stall-margin barrier k_V log(min(m_V, m_α) + eps) on the true airspeed and angle of attack.
#include "../vmath.h"
#include "hyperrl/sim/rotation.h"
#include "stages.h"

namespace hyperrl::env::flight {
namespace {

/// One row per call (called from the simd loop, so its unrolled sums and local arrays vectorise).
template <bool kSparse>
struct RewardKernel {
  Consts c;
  const double* X[12];
  const double* vn[3];
  const double *pref0, *pref1, *pref2, *chiref, *tan0, *tan1, *tan2;
  const double *rphi, *rth, *rp, *rq, *rr, *rin;
  const double *va, *al;
  double *perr, *eal, *course, *rew;

  RewardKernel(const FlightModel& m, FlightData& d, const sim::BatchSim& sim)
      : c(m.k),
        pref0(d.p_ref[0]),
        pref1(d.p_ref[1]),
        pref2(d.p_ref[2]),
        chiref(d.chi_ref),
        tan0(d.tangent[0]),
        tan1(d.tangent[1]),
        tan2(d.tangent[2]),
        rphi(d.ref_phi),
        rth(d.ref_theta),
        rp(d.ref_omega[0]),
        rq(d.ref_omega[1]),
        rr(d.ref_omega[2]),
        rin(d.r_input),
        va(sim.airspeed),
        al(sim.alpha),
        perr(d.path_error),
        eal(d.e_along),
        course(d.course),
        rew(d.reward) {
    for (int j = 0; j < 12; ++j) X[j] = sim.x[j];
    for (int j = 0; j < 3; ++j) vn[j] = sim.v_ned[j];
  }

  /// One tracking term: k1 exp(−k2 |e|), or the banded 1 / loose_value / 0.
  HYPERRL_ENV_INLINE double term(int j, double e) const {
    const double a = vm::fabs(e);
    if constexpr (kSparse) {
      const double in_tight = a <= c.tight[j] ? 1.0 : 0.0;
      const double in_loose = a <= c.loose[j] ? 1.0 : 0.0;
      return in_tight + (1.0 - in_tight) * in_loose * c.loose_value;
    } else {
      return c.k1[j] * vm::exp(-c.k2[j] * a);
    }
  }

  HYPERRL_ENV_INLINE void row(std::size_t i) const {
    const double phi = X[sim::kPhi][i], th = X[sim::kTheta][i], psi = X[sim::kPsi][i];
    const double ex = X[sim::kPn][i] - pref0[i], ey = X[sim::kPe][i] - pref1[i],
                 ez = X[sim::kPd][i] - pref2[i];
    perr[i] = vm::sqrt(ex * ex + ey * ey + ez * ez);
    eal[i] = tan0[i] * ex + tan1[i] * ey + tan2[i] * ez;
    const double chi = vm::atan2(vn[1][i], vn[0][i]);
    course[i] = chi;
    double R[9];
    double sf, cf, st, ct, sp, cp;
    vm::sincos(phi, sf, cf);
    vm::sincos(th, st, ct);
    vm::sincos(psi, sp, cp);
    sim::rot_ned_from_body(cf, sf, ct, st, cp, sp, R);
    const double err[3] = {ex, ey, ez};
    double eb[3];
    sim::body_from_ned(R, err, eb);
    const double e0 = X[sim::kP][i] - rp[i], e1 = X[sim::kQ][i] - rq[i], e2 = X[sim::kR][i] - rr[i],
                 e3 = vm::wrap(phi - rphi[i]), e4 = th - rth[i], e5 = vm::wrap(chi - chiref[i]);
    const double track = term(0, e0) + term(1, e1) + term(2, e2) + term(3, e3) + term(4, e4) +
                         term(5, e5) + term(6, eb[0]) + term(7, eb[1]) + term(8, eb[2]);
    const double ma = vm::clip(1.0 - (al[i] - c.alpha_m) * c.inv_alpha_margin, 0.0, 1.0);
    // lift demand of a level turn at this bank and airspeed, as a share of C_Lmax (cos φ ≤ 1e-3:
    // past 90° of bank no level turn exists, and the margin is 0)
    const double load = c.v_stall2 / vm::max(va[i] * va[i] * vm::max(cf, 1e-3), 1e-9);
    const double mn = vm::clip(1.0 - (load - c.load_m) * c.inv_load_margin, 0.0, 1.0);
    const double m =
        vm::min(vm::min(vm::clip((va[i] - c.v_stall) * c.inv_v_margin, 0.0, 1.0), ma), mn);
    rew[i] = track + c.input_weight * rin[i] + c.kv * vm::log(m + c.eps);
  }
};

template <bool kSparse>
void reward_loop(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
                 std::size_t e) {
  const RewardKernel<kSparse> kern(m, d, sim);
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) kern.row(i);
}

}  // namespace

void reward(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
            std::size_t e) {
  if (m.sparse)
    reward_loop<true>(m, d, sim, b, e);
  else
    reward_loop<false>(m, d, sim, b, e);
}

}  // namespace hyperrl::env::flight
