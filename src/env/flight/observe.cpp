// Observation stage (docs/model.md §6 Observation; §3 measurement noise): 14 normals per row from
// its noise stream perturb ω, V, φ, θ, ψ, χ, the position error and the specific force (the
// airspeed then through the optional low-pass, its state d.va_meas); the 34
// entries are measured − reference errors (the position error also in body axes through the
// measured attitude), the reference and previous commands, the control margins, the segment's κ
// and γ, and the course, each divided by its scale and clipped to [−1, 1].
#include "../vmath.h"
#include "hyperrl/sim/rotation.h"
#include "stages.h"

namespace hyperrl::env::flight {
namespace {

/// One row per call (called from the simd loop, so its local arrays vectorise).
template <bool kNoise>
struct ObsKernel {
  Consts c;
  const double* X[12];
  const double* va;
  double* va_meas;
  const double* fb[3];
  float* O[kObsDim];
  uint64_t *s0, *s1, *s2, *s3;
  const double *pref0, *pref1, *pref2, *chiref, *course, *kap, *cg, *sg;
  const double *rphi, *rth, *rp, *rq, *rr, *rcmp;
  const double* rc[4];
  const double* rf[3];
  const double* cmd[4];
  const double* mar[4];

  ObsKernel(const FlightModel& m, FlightData& d, const sim::BatchSim& sim)
      : c(m.k),
        va(sim.airspeed),
        va_meas(d.va_meas),
        s0(d.rng_noise.s[0]),
        s1(d.rng_noise.s[1]),
        s2(d.rng_noise.s[2]),
        s3(d.rng_noise.s[3]),
        pref0(d.p_ref[0]),
        pref1(d.p_ref[1]),
        pref2(d.p_ref[2]),
        chiref(d.chi_ref),
        course(d.course),
        kap(d.seg_kappa),
        cg(d.seg_cos_gamma),
        sg(d.seg_sin_gamma),
        rphi(d.ref_phi),
        rth(d.ref_theta),
        rp(d.ref_omega[0]),
        rq(d.ref_omega[1]),
        rr(d.ref_omega[2]),
        rcmp(d.ref_chi_psi) {
    for (int j = 0; j < 12; ++j) X[j] = sim.x[j];
    for (int j = 0; j < 3; ++j) {
      fb[j] = sim.f_body[j];
      rf[j] = d.ref_f[j];
    }
    for (int j = 0; j < kObsDim; ++j) O[j] = d.obs[j];
    for (int j = 0; j < 4; ++j) {
      rc[j] = d.ref_cmd[j];
      cmd[j] = d.cmd[j];
      mar[j] = d.margin[j];
    }
  }

  HYPERRL_ENV_INLINE void row(std::size_t i) const {
    const double chr = chiref[i];
    const double phi = X[sim::kPhi][i], th = X[sim::kTheta][i], psi = X[sim::kPsi][i];
    const double ex = X[sim::kPn][i] - pref0[i], ey = X[sim::kPe][i] - pref1[i],
                 ez = X[sim::kPd][i] - pref2[i];
    // measurements: 14 normals from the row's noise stream
    double n0 = 0, n1 = 0, n2 = 0, n3 = 0, n4 = 0, n5 = 0, n6 = 0, n7 = 0, n8 = 0, n9 = 0, n10 = 0,
           n11 = 0, n12 = 0, n13 = 0;
    if constexpr (kNoise) {
      RngWords w{s0[i], s1[i], s2[i], s3[i]};
      vm::normal_pair(w, n0, n1);
      vm::normal_pair(w, n2, n3);
      vm::normal_pair(w, n4, n5);
      vm::normal_pair(w, n6, n7);
      vm::normal_pair(w, n8, n9);
      vm::normal_pair(w, n10, n11);
      vm::normal_pair(w, n12, n13);
      s0[i] = w.s0, s1[i] = w.s1, s2[i] = w.s2, s3[i] = w.s3;
    }
    const double mp = X[sim::kP][i] + c.sig[0] * n0, mq = X[sim::kQ][i] + c.sig[1] * n1,
                 mr = X[sim::kR][i] + c.sig[2] * n2;
    const double raw_va = va[i] + c.sig[3] * n3;
    const double mva = c.va_filter ? va_meas[i] + c.va_gain * (raw_va - va_meas[i]) : raw_va;
    va_meas[i] = mva;
    const double mphi = phi + c.sig[4] * n4, mth = th + c.sig[5] * n5, mpsi = psi + c.sig[6] * n6;
    const double mchi = course[i] + c.sig[7] * n7;
    const double mx = ex + c.sig[8] * n8, my = ey + c.sig[9] * n9, mz = ez + c.sig[10] * n10;
    double R[9];
    double sf, cf, st, ct, sp, cp;
    vm::sincos(mphi, sf, cf);
    vm::sincos(mth, st, ct);
    vm::sincos(mpsi, sp, cp);
    sim::rot_ned_from_body(cf, sf, ct, st, cp, sp, R);
    const double mn[3] = {mx, my, mz};
    double mb[3];
    sim::body_from_ned(R, mn, mb);
    const double* ks = c.inv_obs;
    O[kObsP][i] = vm::obs_clip(mp - rp[i], ks[kObsP]);
    O[kObsQ][i] = vm::obs_clip(mq - rq[i], ks[kObsQ]);
    O[kObsR][i] = vm::obs_clip(mr - rr[i], ks[kObsR]);
    O[kObsVa][i] = vm::obs_clip(mva - c.V, ks[kObsVa]);
    O[kObsPhi][i] = vm::obs_clip(vm::wrap(mphi - rphi[i]), ks[kObsPhi]);
    O[kObsTheta][i] = vm::obs_clip(mth - rth[i], ks[kObsTheta]);
    O[kObsPsi][i] = vm::obs_clip(vm::wrap(mpsi - (chr - rcmp[i])), ks[kObsPsi]);
    O[kObsXb][i] = vm::obs_clip(mb[0], ks[kObsXb]);
    O[kObsYb][i] = vm::obs_clip(mb[1], ks[kObsYb]);
    O[kObsZb][i] = vm::obs_clip(mb[2], ks[kObsZb]);
    O[kObsFx][i] = vm::obs_clip(fb[0][i] + c.sig[11] * n11 - rf[0][i], ks[kObsFx]);
    O[kObsFy][i] = vm::obs_clip(fb[1][i] + c.sig[12] * n12 - rf[1][i], ks[kObsFy]);
    O[kObsFz][i] = vm::obs_clip(fb[2][i] + c.sig[13] * n13 - rf[2][i], ks[kObsFz]);
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      O[kObsRefE + j][i] = vm::obs_clip(rc[j][i], ks[kObsRefE + j]);
      O[kObsPrevE + j][i] = vm::obs_clip(cmd[j][i], ks[kObsPrevE + j]);
      O[kObsMarginE + j][i] = vm::obs_clip(mar[j][i], 1.0);
    }
    O[kObsKappa][i] = vm::obs_clip(kap[i], ks[kObsKappa]);
    O[kObsGamma][i] = vm::obs_clip(vm::atan2(sg[i], cg[i]), ks[kObsGamma]);
    O[kObsXn][i] = vm::obs_clip(mx, ks[kObsXn]);
    O[kObsYn][i] = vm::obs_clip(my, ks[kObsYn]);
    O[kObsZn][i] = vm::obs_clip(mz, ks[kObsZn]);
    double sx, cx, se, ce;
    vm::sincos(mchi, sx, cx);
    vm::sincos(mchi - chr, se, ce);
    O[kObsSinChi][i] = vm::obs_clip(sx, 1.0);
    O[kObsCosChi][i] = vm::obs_clip(cx, 1.0);
    O[kObsSinChiErr][i] = vm::obs_clip(se, 1.0);
    O[kObsCosChiErr][i] = vm::obs_clip(ce, 1.0);
  }
};

template <bool kNoise>
void observe_loop(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
                  std::size_t e) {
  const ObsKernel<kNoise> kern(m, d, sim);
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) kern.row(i);
}

}  // namespace

void observe(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
             std::size_t e) {
  if (m.cfg.noise.enabled)
    observe_loop<true>(m, d, sim, b, e);
  else
    observe_loop<false>(m, d, sim, b, e);
}

void write_row(const FlightModel& m, const FlightData& d, std::size_t i, const StepOutputs& out) {
  if (!d.meta[i].active) {  // a row whose set is exhausted writes zeros (its aircraft is parked)
    if (out.obs) std::fill_n(out.obs + i * kObsDim, kObsDim, 0.0f);
    if (out.lam) std::fill_n(out.lam + i * kLamDim, kLamDim, 0.0f);
    return;
  }
  if (out.obs) {
    float* r = out.obs + i * kObsDim;
    for (int j = 0; j < kObsDim; ++j) r[j] = d.obs[j][i];
  }
  if (out.lam) {
    float* r = out.lam + i * kLamDim;
    for (int j = 0; j < kLamDim; ++j) r[j] = static_cast<float>(d.lam[j][i]);
    const ScenarioSpec& s = d.meta[i].spec;
    if (m.flutter_centre && s.scenario == Scenario::kFlutter && d.lam[lam_fail(s.actuator)][i] > 0)
      r[lam_val(s.actuator)] = static_cast<float>(s.lam_bar);  // while the flutter acts
  }
}

}  // namespace hyperrl::env::flight
