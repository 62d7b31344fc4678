// Disturbance stage (docs/model.md §3 Atmosphere (steady wind, Dryden), Δ_C, delay and
// measurement noise): the wind of the coming step, then after the step the Dryden filters and the
// Δ_C walk advance; and the start of a row's streams at reset.
#include "../vmath.h"
#include "hyperrl/sim/rotation.h"
#include "stages.h"

namespace hyperrl::env::flight {
namespace {

/// wind_ned = steady + R_Ib g, one row per call (called from the simd loop, so its local arrays
/// are scalarised after inlining).
struct WindKernel {
  const double *phi, *th, *psi;
  const double* ws[3];
  const double* g[3];
  double* wind[3];

  WindKernel(const FlightData& d, sim::BatchSim& sim)
      : phi(sim.x[sim::kPhi]), th(sim.x[sim::kTheta]), psi(sim.x[sim::kPsi]) {
    for (int j = 0; j < 3; ++j) {
      ws[j] = d.wind_steady[j];
      g[j] = d.dryden.gust[j];
      wind[j] = sim.wind[j];
    }
  }

  HYPERRL_ENV_INLINE void row(std::size_t i) const {
    double R[9];
    double sf, cf, st, ct, sp, cp;
    vm::sincos(phi[i], sf, cf);
    vm::sincos(th[i], st, ct);
    vm::sincos(psi[i], sp, cp);
    sim::rot_ned_from_body(cf, sf, ct, st, cp, sp, R);
    const double base[3] = {ws[0][i], ws[1][i], ws[2][i]};
    const double gust[3] = {g[0][i], g[1][i], g[2][i]};
    double w[3];
    sim::ned_from_body_plus(base, R, gust, w);
    wind[0][i] = w[0];
    wind[1][i] = w[1];
    wind[2][i] = w[2];
  }
};

/// Δ_C: a walk towards a target at the episode's speed; on arrival the step's candidate (one
/// uniform per channel, drawn every step) becomes the next target.
void delta_c_walk(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b,
                  std::size_t e) {
  uint64_t* __restrict s0 = d.rng_dc.s[0];
  uint64_t* __restrict s1 = d.rng_dc.s[1];
  uint64_t* __restrict s2 = d.rng_dc.s[2];
  uint64_t* __restrict s3 = d.rng_dc.s[3];
  // one channel per pass: the four stream words are carried through the six passes in order
  for (int j = 0; j < 6; ++j) {
    const double mx = m.k.dc_max[j];
    double* __restrict val = sim.delta_C[j];
    double* __restrict tgt = d.dc_target[j];
    const double* __restrict spd = d.dc_step[j];
#pragma omp simd
    for (std::size_t i = b; i < e; ++i) {
      RngWords w{s0[i], s1[i], s2[i], s3[i]};
      const double cand = mx * (2.0 * rng_uniform(w) - 1.0);
      s0[i] = w.s0, s1[i] = w.s1, s2[i] = w.s2, s3[i] = w.s3;
      const double v = val[i], t = tgt[i], st = spd[i];
      const double diff = t - v;
      const double stepped = v + (diff > 0.0 ? st : -st);
      // 0/1 blend (exact for finite values): a select on a compare does not vectorise here
      const double reach = vm::fabs(diff) <= st ? 1.0 : 0.0;
      val[i] = reach * t + (1.0 - reach) * stepped;
      tgt[i] = reach * cand + (1.0 - reach) * t;
    }
  }
}

}  // namespace

void wind_ned(const FlightModel&, FlightData& d, sim::BatchSim& sim, std::size_t b, std::size_t e) {
  const WindKernel kern(d, sim);
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) kern.row(i);
}

void advance_disturbances(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b,
                          std::size_t e) {
  if (m.cfg.dryden.enabled) dryden_step(m.dryden, d.dryden, d.rng_dryden, b, e);
  if (m.cfg.delta_c.enabled) delta_c_walk(m, d, sim, b, e);
}

void start_disturbances(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i,
                        uint64_t seed_dryden, uint64_t seed_dc, uint64_t seed_noise) {
  const EnvConfig& cfg = m.cfg;
  // Dryden from its stationary law
  Rng rd(seed_dryden, 0);
  if (cfg.dryden.enabled)
    dryden_init_row(m.dryden, d.dryden, i, rd);
  else
    dryden_zero(d.dryden, i, i + 1);
  d.rng_dryden.set(i, rd);
  // Δ_C: value, first target and walk speed per coefficient
  Rng rc(seed_dc, 0);
  const sim::AircraftParams& p = m.ac.p;
  const double rate[6] = {p.dCX_rate, p.dCY_rate, p.dCZ_rate, p.dCl_rate, p.dCm_rate, p.dCn_rate};
  for (int j = 0; j < 6; ++j) {
    const double mx = m.k.dc_max[j];
    sim.delta_C[j][i] = rc.uniform(-mx, mx);
    d.dc_target[j][i] = rc.uniform(-mx, mx);
    d.dc_step[j][i] =
        cfg.delta_c.enabled
            ? rc.uniform(cfg.delta_c.speed_min_frac, cfg.delta_c.speed_max_frac) * rate[j] * cfg.dt
            : 0.0 * rc.uniform();
  }
  d.rng_dc.set(i, rc);
  d.rng_noise.set(i, Rng(seed_noise, 0));
}

}  // namespace hyperrl::env::flight
