// Reset stage (docs/model.md §5 Scenarios and episode sets): episode k of the set {protocol, seed}
// draws everything from Rng(seed, k) in a fixed order (sub-stream seeds, steady wind, delay,
// initial course, start offsets, path, failure history), starts at the trim of its first segment
// with small offsets (or, for a share of the episodes, in an upset drawn from a stream of its own),
// and writes its first observation. Rows with nothing to run are parked.
#include <algorithm>
#include <cmath>

#include "../vmath.h"
#include "hyperrl/sim/rotation.h"
#include "stages.h"

namespace hyperrl::env::flight {

void park_row(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i) {
  RowMeta& r = d.meta[i];
  r.active = 0;
  Path& path = d.paths[i];
  path.count = 1;
  path.seg[0] = Segment{};
  path.seg[0].duration_s = 1e12;
  path.seg[0].p0[2] = -m.cfg.path.altitude_m;
  path.seg[0].prim = m.prims->straight();
  load_segment(m, d, i, 0);
  const sim::TrimResult& t = (*m.prims)[m.prims->straight()].trim;
  sim::StateVector X = t.x;
  X[sim::kPd] = -m.cfg.path.altitude_m;
  sim.set_state(i, X);
  sim.set_command(i, t.cmd);
  for (int j = 0; j < 3; ++j) sim.wind[j][i] = d.wind_steady[j][i] = 0.0;
  for (int j = 0; j < 6; ++j) sim.delta_C[j][i] = d.dc_target[j][i] = d.dc_step[j][i] = 0.0;
  sim.delay[i] = 0.0;
  const double lam[kLamDim] = {};
  set_failure(m, d, sim, i, lam);
  dryden_zero(d.dryden, i, i + 1);
  for (int j = 0; j < 4; ++j) {
    d.cmd[j][i] = t.cmd[j];
    d.margin[j][i] = 1.0;
    d.act[j][i] = 0.0;
  }
  d.tau[i] = d.e_along[i] = d.path_error[i] = d.reward[i] = d.r_input[i] = 0.0;
  const Rng r0(0, 0);
  d.rng_dryden.set(i, r0);
  d.rng_dc.set(i, r0);
  d.rng_noise.set(i, r0);
  sim.update_row_outputs(i, i + 1);
  for (int j = 0; j < kObsDim; ++j) d.obs[j][i] = 0.0f;
}

namespace {

// the upset stream of an episode: its own generator (seed_scn, kUpsetStream), so that an upset
// share of 0 leaves every other draw of the episode as it was
constexpr uint64_t kUpsetStream = 0x7570736574ULL;  // "upset"

/// Draws whether an episode of `protocol` starts in an upset and, if so, its kind, and moves the
/// trim state X (air-relative body velocity) into it (docs/model.md §5, "Upsets").
int32_t apply_upset(const FlightModel& m, Protocol protocol, uint64_t seed_scn,
                    sim::StateVector& X) {
  const UpsetConfig& u = m.cfg.upset;
  const double share = protocol == Protocol::kTrain ? u.share : u.eval_share;
  if (share <= 0.0) return 0;
  Rng g(seed_scn, kUpsetStream);
  if (g.uniform() >= share) return 0;
  const double deg = vm::kPi / 180.0;
  const int32_t kind = 1 + static_cast<int32_t>(g.uniform() * 3.0);
  if (kind == 1) {  // bank, either side
    const double side = g.uniform() < 0.5 ? -1.0 : 1.0;
    X[sim::kPhi] = side * g.uniform(u.bank_min_deg, u.bank_max_deg) * deg;
  } else if (kind == 2) {  // nose-high and slow: the body (and the velocity with it) pitched up
    X[sim::kTheta] += g.uniform(u.pitch_min_deg, u.pitch_max_deg) * deg;
    const double f = g.uniform(u.slow_min, u.slow_max);
    for (int c = 0; c < 3; ++c) X[sim::kU + c] *= f;
  } else {  // stalled: α past the stall angle, slow, at the trim sideslip angle
    const double a = g.uniform(u.alpha_min, u.alpha_max) * m.stall.alpha;
    const double f = g.uniform(u.slow_min, u.slow_max);
    const double uu = X[sim::kU], vv = f * X[sim::kV], ww = X[sim::kW];
    const double V = f * std::sqrt(uu * uu + X[sim::kV] * X[sim::kV] + ww * ww);
    X[sim::kV] = vv;
    const double vxz = std::sqrt(std::max(V * V - vv * vv, 0.0));
    X[sim::kU] = vxz * std::cos(a);
    X[sim::kW] = vxz * std::sin(a);
  }
  return kind;
}

}  // namespace

void reset_row(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i) {
  const EnvConfig& cfg = m.cfg;
  const EpisodeSet& set = d.set;
  RowMeta& r = d.meta[i];
  const int64_t index =
      set.episode_of(static_cast<int64_t>(i), r.started, static_cast<int64_t>(m.N));
  if (set.past_end(index)) {
    park_row(m, d, sim, i);
    return;
  }
  ++r.started;
  r.active = 1;
  r.index = index;
  r.step = 0;
  r.cursor = 0;
  r.err = PathErrorStats{};
  r.diag = EpisodeDiag{};
  r.ret = 0.0;
  // the episode's generator and its sub-streams, drawn in a fixed order
  Rng ep(set.seed, static_cast<uint64_t>(index));
  const uint64_t seed_scn = ep.next_u64(), seed_dry = ep.next_u64(), seed_dc = ep.next_u64(),
                 seed_noise = ep.next_u64();
  const double wind_speed = ep.uniform(cfg.wind.speed_min_mps, cfg.wind.speed_max_mps);
  const double wind_dir =
      ep.uniform(cfg.wind.heading_min_deg, cfg.wind.heading_max_deg) * vm::kPi / 180.0;
  const double delay_u = ep.uniform();
  const double chi0 = ep.uniform(0.0, vm::kTwoPi);
  const double off[4] = {ep.uniform(-1.0, 1.0), ep.uniform(-1.0, 1.0), ep.uniform(-1.0, 1.0),
                         ep.uniform(-1.0, 1.0)};
  const double p0[3] = {0.0, 0.0, -cfg.path.altitude_m};
  d.paths[i] = generate_path(cfg.path, *m.prims, m.k.rmax * cfg.episode_s + 10.0, chi0, p0, ep);
  Rng scn(seed_scn, static_cast<uint64_t>(set.protocol));
  r.spec = draw_scenario(cfg.scenario, set.protocol, m.steps_per_episode, cfg.dt, scn);

  // steady wind, delay
  const double ws = cfg.wind.enabled ? wind_speed : 0.0;
  d.wind_steady[0][i] = ws * std::cos(wind_dir);
  d.wind_steady[1][i] = ws * std::sin(wind_dir);
  d.wind_steady[2][i] = 0.0;
  // training episodes start the delay's range at train_min_fraction; 0 gives u · max · dt exactly
  const DelayConfig& dl = cfg.delay;
  const double d_lo = set.protocol == Protocol::kTrain ? dl.train_min_fraction : 0.0;
  r.delay = dl.enabled ? (d_lo + delay_u * (dl.max_fraction - d_lo)) * cfg.dt : 0.0;
  sim.delay[i] = r.delay;
  // Dryden from its stationary law, Δ_C walk, noise stream
  start_disturbances(m, d, sim, i, seed_dry, seed_dc, seed_noise);

  // reference at τ = 0 and the initial state: trim of the first segment, small offsets
  d.tau[i] = 0.0;
  load_segment(m, d, i, 0);
  const Segment& s0 = d.paths[i].seg[0];
  const PathPoint pp = evaluate(s0, m.k.V, 0.0);
  const sim::TrimResult& t = (*m.prims)[s0.prim].trim;
  sim::StateVector X = t.x;
  const PathConfig& pc = cfg.path;
  X[sim::kPn] = pp.p[0] + pc.start_offset_m * off[0];
  X[sim::kPe] = pp.p[1] + pc.start_offset_m * off[1];
  X[sim::kPd] = pp.p[2] + pc.start_offset_z_m * off[2];
  X[sim::kPsi] = pp.chi - t.chi_minus_psi + pc.start_heading_offset_rad * off[3];
  r.upset = apply_upset(m, set.protocol, seed_scn, X);
  r.recovered_step = -1;
  // air-relative velocity at trim plus the local wind in body axes
  const auto Rm = sim::rotation_ned_from_body(X[sim::kPhi], X[sim::kTheta], X[sim::kPsi]);
  double R[9];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) R[3 * a + b] = Rm[a][b];
  const double gb[3] = {d.dryden.gust[0][i], d.dryden.gust[1][i], d.dryden.gust[2][i]};
  const double wsn[3] = {d.wind_steady[0][i], d.wind_steady[1][i], d.wind_steady[2][i]};
  double wn[3], wsb[3];
  sim::ned_from_body_plus(wsn, R, gb, wn);
  sim::body_from_ned(R, wsn, wsb);
  for (int c = 0; c < 3; ++c) X[sim::kU + c] += wsb[c] + gb[c];
  sim.set_state(i, X);
  sim.set_command(i, t.cmd);
  for (int c = 0; c < 3; ++c) sim.wind[c][i] = wn[c];
  for (int j = 0; j < 4; ++j) {
    d.cmd[j][i] = t.cmd[j];
    d.margin[j][i] = 1.0;
  }
  double lam[kLamDim];
  lambda_at(r.spec, 0, &r.cursor, lam);
  set_failure(m, d, sim, i, lam);
  sim.update_row_outputs(i, i + 1);
  sample_reference(m, d, i, i + 1);
  reward(m, d, sim, i, i + 1);
  d.va_meas[i] = sim.airspeed[i];  // the airspeed filter starts on the true airspeed
  observe(m, d, sim, i, i + 1);
}

}  // namespace hyperrl::env::flight
