// Reference stage (docs/model.md §4 Paths and the virtual vehicle): the virtual vehicle's path
// time τ_{k+1} = τ_k + Δt clip(w_p t̂ᵀv_I / V + w_c + w_a Ṽ_r / V + k_s e_along / V, r_min, r_max)
// (progress: w = (1, 0, 0); clock: (0, 1, 0); blend: (w, 1 − w, 0); airspeed: (1, 1, −1)), segment
// changes (with the optional roll-in of the trim references), and the closed-form reference point,
// course and tangent at τ.
#include <cmath>

#include "../vmath.h"
#include "stages.h"

namespace hyperrl::env::flight {
namespace {

/// The reference at τ (closed-form helix; a straight when turn = 0), one row per call.
struct SampleKernel {
  const double *tau, *t0, *x0, *y0, *z0, *chi0, *sin0, *cos0, *kap, *invk, *turn, *Vh, *Vz, *cg,
      *sg;
  double *pref0, *pref1, *pref2, *chiref, *tan0, *tan1, *tan2;

  explicit SampleKernel(FlightData& d)
      : tau(d.tau),
        t0(d.seg_t0),
        x0(d.seg_p0[0]),
        y0(d.seg_p0[1]),
        z0(d.seg_p0[2]),
        chi0(d.seg_chi0),
        sin0(d.seg_sin0),
        cos0(d.seg_cos0),
        kap(d.seg_kappa),
        invk(d.seg_inv_kappa),
        turn(d.seg_turn),
        Vh(d.seg_vh),
        Vz(d.seg_vz),
        cg(d.seg_cos_gamma),
        sg(d.seg_sin_gamma),
        pref0(d.p_ref[0]),
        pref1(d.p_ref[1]),
        pref2(d.p_ref[2]),
        chiref(d.chi_ref),
        tan0(d.tangent[0]),
        tan1(d.tangent[1]),
        tan2(d.tangent[2]) {}

  HYPERRL_ENV_INLINE void row(std::size_t i) const {
    const double s = tau[i] - t0[i];
    const double chr = chi0[i] + kap[i] * Vh[i] * s;
    double sc, cc;
    vm::sincos(chr, sc, cc);
    const double xs = x0[i] + Vh[i] * s * cos0[i], ys = y0[i] + Vh[i] * s * sin0[i];
    const double xt = x0[i] + (sc - sin0[i]) * invk[i], yt = y0[i] - (cc - cos0[i]) * invk[i];
    const double px = xs + turn[i] * (xt - xs), py = ys + turn[i] * (yt - ys);
    const double pz = z0[i] + Vz[i] * s;
    pref0[i] = px, pref1[i] = py, pref2[i] = pz, chiref[i] = chr;
    tan0[i] = cg[i] * cc, tan1[i] = cg[i] * sc, tan2[i] = -sg[i];
  }
};

// The trim references of row i: a + w (b − a), the previous segment's trim a moved a fraction w of
// the way to this one's b during a roll-in; set_trim(d, i, t) writes trim t itself (x + 0 = x).
void set_trim(FlightData& d, std::size_t i, const sim::TrimResult& a, const sim::TrimResult& b,
              double w) {
  const auto mix = [&](double x, double y) { return x + w * (y - x); };
  d.ref_phi[i] = mix(a.phi, b.phi);
  d.ref_theta[i] = mix(a.theta, b.theta);
  const int rates[3] = {sim::kP, sim::kQ, sim::kR};
  for (int j = 0; j < 3; ++j) d.ref_omega[j][i] = mix(a.x[rates[j]], b.x[rates[j]]);
  for (int j = 0; j < 4; ++j) d.ref_cmd[j][i] = mix(a.cmd[j], b.cmd[j]);
  for (int j = 0; j < 3; ++j) d.ref_f[j][i] = mix(a.specific_force[j], b.specific_force[j]);
  d.ref_chi_psi[i] = mix(a.chi_minus_psi, b.chi_minus_psi);
}
void set_trim(FlightData& d, std::size_t i, const sim::TrimResult& t) { set_trim(d, i, t, t, 0.0); }

}  // namespace

void load_segment(const FlightModel& m, FlightData& d, std::size_t i, int s) {
  const Segment& g = d.paths[i].seg[s];
  const Primitive& pr = (*m.prims)[g.prim];
  const double V = m.k.V;
  d.seg_t0[i] = g.t0_s;
  d.seg_end[i] = g.t0_s + g.duration_s;
  for (int j = 0; j < 3; ++j) d.seg_p0[j][i] = g.p0[j];
  d.seg_chi0[i] = g.chi0_rad;
  d.seg_sin0[i] = std::sin(g.chi0_rad);
  d.seg_cos0[i] = std::cos(g.chi0_rad);
  d.seg_kappa[i] = g.kappa;
  d.seg_inv_kappa[i] = g.kappa != 0.0 ? 1.0 / g.kappa : 0.0;
  d.seg_turn[i] = g.kappa != 0.0 ? 1.0 : 0.0;
  d.seg_cos_gamma[i] = std::cos(g.gamma);
  d.seg_sin_gamma[i] = std::sin(g.gamma);
  d.seg_vh[i] = V * std::cos(g.gamma);
  d.seg_vz[i] = -V * std::sin(g.gamma);
  set_trim(d, i, pr.trim);
  d.meta[i].seg = s;
}

void advance_reference(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
                       std::size_t e) {
  const Consts c = m.k;
  double* __restrict tau = d.tau;
  const double* __restrict eal = d.e_along;
  const double *t0 = d.tangent[0], *t1 = d.tangent[1], *t2 = d.tangent[2];
  const double *v0 = sim.v_ned[0], *v1 = sim.v_ned[1], *v2 = sim.v_ned[2];
  const double* vam = d.va_meas;
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) {
    // the aircraft's progress along the tangent of the last reference sample (its GNSS velocity)
    // and the airspeed of the last observation
    const double along = (t0[i] * v0[i] + t1[i] * v1[i] + t2[i] * v2[i]) / c.V;
    const double rate =
        c.w_progress * along + c.w_clock + c.w_air * (vam[i] / c.V) + c.ks * eal[i] / c.V;
    tau[i] += c.dt * vm::clip(rate, c.rmin, c.rmax);
  }
  // rows whose τ left their segment move to the segment holding τ (scalar, rare)
  const double* end = d.seg_end;
  for (std::size_t i = b; i < e; ++i) {
    if (tau[i] >= end[i]) load_segment(m, d, i, find_segment(d.paths[i], tau[i], d.meta[i].seg));
  }
  // roll-in: after a segment change the trim references move from the previous segment's to this
  // one's over c.roll_in of path time (τ moves at most Δt · rate_max a step, so the step that
  // leaves the window is inside the second test and writes this segment's trim exactly)
  if (c.roll_in <= 0.0) return;
  const double window = c.roll_in + 2.0 * c.dt * c.rmax;
  for (std::size_t i = b; i < e; ++i) {
    const int s = d.meta[i].seg;
    const double into = tau[i] - d.seg_t0[i];
    if (s == 0 || into >= window) continue;
    const Segment* seg = d.paths[i].seg;
    const sim::TrimResult& now = (*m.prims)[seg[s].prim].trim;
    if (into < c.roll_in)
      set_trim(d, i, (*m.prims)[seg[s - 1].prim].trim, now, into / c.roll_in);
    else
      set_trim(d, i, now);
  }
}

void sample_reference(const FlightModel&, FlightData& d, std::size_t b, std::size_t e) {
  const SampleKernel kern(d);
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) kern.row(i);
}

}  // namespace hyperrl::env::flight
