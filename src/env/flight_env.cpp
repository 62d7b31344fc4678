// FlightVecEnv: the batched path-following task (SPEC §1–3). Per-row data lives in SoA arrays
// padded to kLanes; each worker runs the whole step pipeline on its own kLanes-aligned slice, in
// chunks that stay in cache. Vector phases are branch-free `omp simd` loops (vmath.h); the rare
// per-row events (segment changes, failures, episode ends) are short scalar passes.
#include "hyperrl/env/flight_env.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "hyperrl/core/error.h"
#include "hyperrl/env/dryden.h"
#include "vmath.h"

namespace hyperrl::env {
namespace {

constexpr std::size_t L = sim::BatchSim::kLanes;
constexpr std::size_t kChunk = 256;  // rows per pass through the pipeline (cache-resident)

// Double arrays of a row (each padded rows long).
// clang-format off
enum DArr : int {
  kAct0 = 0, kAct1, kAct2, kAct3,            // actions of this step (unclipped), -
  kCmd0, kCmd1, kCmd2, kCmd3,                // last applied clipped command [rad, rad, rad, rev/s]
  kMar0, kMar1, kMar2, kMar3,                // its control margin, -
  kRin,                                      // barrier + rate part of the reward, -
  kTau, kEalong, kPathErr, kReward,          // s, m, m, -
  kXu, kXv0, kXv1, kXw0, kXw1, kGu, kGv, kGw,  // Dryden states and body gusts, m/s
  kDcT0, kDcT1, kDcT2, kDcT3, kDcT4, kDcT5,  // Δ_C targets, - (values live in sim.delta_C)
  kDcS0, kDcS1, kDcS2, kDcS3, kDcS4, kDcS5,  // Δ_C walk step per Δt, -
  kWs0, kWs1, kWs2,                          // steady wind, NED, m/s
  kSegT0, kSegEnd, kSegX0, kSegY0, kSegZ0,   // current segment: start time, end time, start point
  kSegChi0, kSegSin0, kSegCos0, kSegKappa, kSegInvK, kSegTurn, kSegVh, kSegVz, kSegCg, kSegSg,
  kRefPhi, kRefTheta, kRefP, kRefQ, kRefR,   // trim of the current segment
  kRefC0, kRefC1, kRefC2, kRefC3, kRefF0, kRefF1, kRefF2, kRefCmp,
  kPref0, kPref1, kPref2, kChiRef, kTan0, kTan1, kTan2,  // reference sampled at τ
  kLam0, kLam1, kLam2, kLam3, kLam4, kLam5,  // λ of the next step
  kNumD
};
// clang-format on
constexpr int kNumU = 12;  // three generators (Dryden, Δ_C, noise) × four words

enum Cause : int32_t { kRunning = 0, kTimeLimit, kPathError, kNonfinite, kAirspeed };
const char* cause_name(int32_t c) {
  switch (c) {
    case kTimeLimit:
      return "time_limit";
    case kPathError:
      return "path_error";
    case kNonfinite:
      return "nonfinite";
    case kAirspeed:
      return "airspeed";
    default:
      return "running";
  }
}

/// Loop-invariant constants of the vector phases.
struct Consts {
  double lo[4], hi[4], s[4], inv_s[4];  // command limits and action scales
  double inv_cmd[4];                    // 1 / command saturation (observation scale)
  double k3, k4, eps;
  double k1[9], k2[9], tight[9], loose[9], loose_value;
  double input_weight;  // 1: add the barrier and rate terms, 0: tracking only
  double dt, V, ks, rmin, rmax;
  double inv_obs[kObsDim];
  double sig[14];  // noise σ: ω(3), V, φ, θ, ψ, χ, x, y, z, f(3)
  double dc_max[6];
};

/// Per-row scalar bookkeeping (plain data, checkpointed as bytes).
struct RowMeta {
  int64_t step = 0;                      // steps taken in the episode
  int64_t index = 0;                     // episode index
  int64_t started = 0;                   // episodes started in this row
  int64_t nonfinite = 0;                 // non-finite terminations in this row
  int32_t seg = 0;                       // current segment
  int32_t cursor = 0;                    // flutter hold cursor
  int32_t active = 1;                    // 0: set exhausted
  int32_t cause = 0;                     // Cause of the last ended episode
  double sum_e = 0, max_e = 0, ret = 0;  // episode statistics
  double delay = 0;                      // s
  ScenarioSpec spec;
};

void* aligned_buffer(std::size_t bytes) {
  void* p = std::aligned_alloc(64, (bytes + 63) / 64 * 64);
  if (!p) throw std::bad_alloc();
  std::memset(p, 0, (bytes + 63) / 64 * 64);
  return p;
}
struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};

}  // namespace

RowSnapshot snapshot_of(const FlightVecEnv::Impl& m, std::size_t i);

struct FlightVecEnv::Impl {
  EnvConfig cfg;
  sim::Aircraft ac;
  FlightEnvOptions opt;
  std::shared_ptr<const PrimitiveTable> prims;
  DrydenDiscrete dryden;
  sim::BatchSim sim;
  std::unique_ptr<ThreadPool> own_pool;
  ThreadPool* pool = nullptr;
  std::size_t N = 0, P = 0;
  int64_t steps_per_episode = 0;
  bool train = true;
  EpisodeSet set;  // the episodes reset() starts
  Consts k{};

  std::unique_ptr<void, FreeDeleter> dbuf, ubuf, fbuf;
  double* d[kNumD];
  uint64_t* u[kNumU];
  float* o[kObsDim];
  RngLanes rng_dry, rng_dc, rng_noise;
  DrydenLanes dl;
  std::vector<RowMeta> meta;
  std::vector<RowSnapshot>
      final_snaps;  // [N] last step of the episode that just ended (when captured)
  std::vector<Path> paths;
  std::vector<EpisodeInfo> pending;
  std::vector<uint8_t> has_pending;
  std::vector<EpisodeInfo> finished;

  bool profiling = false;
  StepProfile prof;

  Impl(const EnvConfig& c, const sim::Aircraft& a, const FlightEnvOptions& op)
      : cfg(c),
        ac(a),
        opt(op),
        sim(a, static_cast<std::size_t>(std::max(1, op.num_envs)),
            sim::BatchOptions{c.dt, c.delay.enabled, true}) {
    if (op.num_envs < 1) throw Error("FlightVecEnv: num_envs must be >= 1");
    N = static_cast<std::size_t>(op.num_envs);
    P = sim.padded_rows();
    steps_per_episode = cfg.episode_steps();
    train = cfg.mode == "train";
    set = op.episodes;
    prims = op.primitives ? op.primitives : std::make_shared<const PrimitiveTable>(a, cfg.path);
    dryden = DrydenDiscrete::make(cfg.dryden, cfg.path.airspeed_mps, cfg.dt);
    if (op.pool) {
      pool = op.pool;
    } else {
      own_pool = std::make_unique<ThreadPool>(std::max(1, op.threads));
      pool = own_pool.get();
    }
    // buffers
    dbuf.reset(aligned_buffer(sizeof(double) * kNumD * P));
    ubuf.reset(aligned_buffer(sizeof(uint64_t) * kNumU * P));
    fbuf.reset(aligned_buffer(sizeof(float) * kObsDim * P));
    for (int j = 0; j < kNumD; ++j) d[j] = static_cast<double*>(dbuf.get()) + j * P;
    for (int j = 0; j < kNumU; ++j) u[j] = static_cast<uint64_t*>(ubuf.get()) + j * P;
    for (int j = 0; j < kObsDim; ++j) o[j] = static_cast<float*>(fbuf.get()) + j * P;
    for (int w = 0; w < 4; ++w) {
      rng_dry.s[w] = u[w];
      rng_dc.s[w] = u[4 + w];
      rng_noise.s[w] = u[8 + w];
    }
    dl.xu = d[kXu];
    dl.xv[0] = d[kXv0];
    dl.xv[1] = d[kXv1];
    dl.xw[0] = d[kXw0];
    dl.xw[1] = d[kXw1];
    dl.gust[0] = d[kGu];
    dl.gust[1] = d[kGv];
    dl.gust[2] = d[kGw];
    meta.assign(P, RowMeta{});
    paths.assign(P, Path{});
    pending.assign(N, EpisodeInfo{});
    has_pending.assign(N, 0);
    finished.reserve(2 * N);
    make_consts();
    // padding rows fly a benign straight trim forever
    for (std::size_t i = N; i < P; ++i) park_row(i);
  }

  void make_consts() {
    const sim::AircraftParams& p = ac.p;
    const double lo[4] = {-p.dE_max, -p.dA_max, -p.dR_max, p.n_min};
    const double hi[4] = {p.dE_max, p.dA_max, p.dR_max, p.n_max};
    const double s[4] = {p.dE_max, p.dA_max, p.dR_max, 0.5 * p.n_max};
    for (int j = 0; j < 4; ++j) {
      k.lo[j] = lo[j];
      k.hi[j] = hi[j];
      k.s[j] = s[j];
      k.inv_s[j] = 1.0 / s[j];
      k.inv_cmd[j] = 1.0 / hi[j];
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
    k.V = cfg.path.airspeed_mps;
    k.ks = cfg.virtual_vehicle.k_s;
    k.rmin = cfg.virtual_vehicle.rate_min;
    k.rmax = cfg.virtual_vehicle.rate_max;
    const std::array<double, kObsDim> sc = obs_scales(cfg.obs_scale, ac);
    for (int j = 0; j < kObsDim; ++j) k.inv_obs[j] = 1.0 / sc[j];
    const NoiseConfig& n = cfg.noise;
    const double sig[14] = {n.omega_radps, n.omega_radps, n.omega_radps, n.airspeed_mps, n.phi_rad,
                            n.theta_rad,   n.psi_rad,     n.chi_rad,     n.xy_m,         n.xy_m,
                            n.z_m,         n.f_mps2,      n.f_mps2,      n.f_mps2};
    for (int j = 0; j < 14; ++j) k.sig[j] = n.enabled ? sig[j] : 0.0;
    const double dcm[6] = {p.dCX_max, p.dCY_max, p.dCZ_max, p.dCl_max, p.dCm_max, p.dCn_max};
    for (int j = 0; j < 6; ++j) k.dc_max[j] = cfg.delta_c.enabled ? dcm[j] : 0.0;
  }

  // ---- per-row scalar helpers -----------------------------------------------------------------

  /// Copies segment `s` of row i's path and its trim into the row's reference arrays.
  void load_segment(std::size_t i, int s) {
    const Segment& g = paths[i].seg[s];
    const Primitive& pr = (*prims)[g.prim];
    const double V = k.V;
    d[kSegT0][i] = g.t0_s;
    d[kSegEnd][i] = g.t0_s + g.duration_s;
    d[kSegX0][i] = g.p0[0];
    d[kSegY0][i] = g.p0[1];
    d[kSegZ0][i] = g.p0[2];
    d[kSegChi0][i] = g.chi0_rad;
    d[kSegSin0][i] = std::sin(g.chi0_rad);
    d[kSegCos0][i] = std::cos(g.chi0_rad);
    d[kSegKappa][i] = g.kappa;
    d[kSegInvK][i] = g.kappa != 0.0 ? 1.0 / g.kappa : 0.0;
    d[kSegTurn][i] = g.kappa != 0.0 ? 1.0 : 0.0;
    d[kSegCg][i] = std::cos(g.gamma);
    d[kSegSg][i] = std::sin(g.gamma);
    d[kSegVh][i] = V * std::cos(g.gamma);
    d[kSegVz][i] = -V * std::sin(g.gamma);
    const sim::TrimResult& t = pr.trim;
    d[kRefPhi][i] = t.phi;
    d[kRefTheta][i] = t.theta;
    d[kRefP][i] = t.x[sim::kP];
    d[kRefQ][i] = t.x[sim::kQ];
    d[kRefR][i] = t.x[sim::kR];
    for (int j = 0; j < 4; ++j) d[kRefC0 + j][i] = t.cmd[j];
    for (int j = 0; j < 3; ++j) d[kRefF0 + j][i] = t.specific_force[j];
    d[kRefCmp][i] = t.chi_minus_psi;
    meta[i].seg = s;
  }

  /// Sets row i's failure inputs for the coming step from λ (kLam*).
  void apply_lambda(std::size_t i, const double lam[6]) {
    for (int j = 0; j < 6; ++j) d[kLam0 + j][i] = lam[j];
    for (int a = 0; a < sim::kNumActuators; ++a) {
      sim.stuck_mask[a][i] = 0.0;
      sim.stuck_value[a][i] = 0.0;
    }
    for (int f = 0; f < 3; ++f) {
      if (lam[2 * f] != 0.0) {
        const sim::ActuatorIndex a = actuator_index(f);
        sim.stuck_mask[a][i] = 1.0;
        sim.stuck_value[a][i] = lam[2 * f + 1] * ac.actuator_max(a);
      }
    }
  }

  /// Sets the true-output arrays of row i from its state (scalar; used after a reset).
  void row_outputs(std::size_t i) {
    const sim::StateVector X = sim.state(i);
    const sim::Vec3 w = {sim.wind[0][i], sim.wind[1][i], sim.wind[2][i]};
    sim::CoeffVector dc;
    for (int j = 0; j < 6; ++j) dc[j] = sim.delta_C[j][i];
    sim::AirData air;
    const sim::ForcesMoments fm = sim::forces_moments(ac, X, w, dc, &air);
    sim.airspeed[i] = air.airspeed;
    sim.alpha[i] = air.alpha;
    sim.beta[i] = air.beta;
    const sim::Vec3 vn = sim::velocity_ned(X);
    for (int j = 0; j < 3; ++j) {
      sim.f_body[j][i] = fm.force[j] / ac.p.mass;
      sim.v_ned[j][i] = vn[j];
    }
    sim.nonfinite[i] = 0;
  }

  /// A row with nothing to run (padding, or an exhausted evaluation row): straight trim, no
  /// disturbances, zero observation.
  void park_row(std::size_t i) {
    RowMeta& m = meta[i];
    m.active = 0;
    Path& path = paths[i];
    path.count = 1;
    path.seg[0] = Segment{};
    path.seg[0].duration_s = 1e12;
    path.seg[0].p0[2] = -cfg.path.altitude_m;
    path.seg[0].prim = prims->straight();
    load_segment(i, 0);
    const sim::TrimResult& t = (*prims)[prims->straight()].trim;
    sim::StateVector X = t.x;
    X[sim::kPd] = -cfg.path.altitude_m;
    sim.set_state(i, X);
    sim.set_command(i, t.cmd);
    for (int j = 0; j < 3; ++j) sim.wind[j][i] = d[kWs0 + j][i] = 0.0;
    for (int j = 0; j < 6; ++j) sim.delta_C[j][i] = d[kDcT0 + j][i] = d[kDcS0 + j][i] = 0.0;
    sim.delay[i] = 0.0;
    const double lam[6] = {0, 0, 0, 0, 0, 0};
    apply_lambda(i, lam);
    dryden_zero(dl, i, i + 1);
    for (int j = 0; j < 4; ++j) {
      d[kCmd0 + j][i] = t.cmd[j];
      d[kMar0 + j][i] = 1.0;
      d[kAct0 + j][i] = 0.0;
    }
    d[kTau][i] = d[kEalong][i] = d[kPathErr][i] = d[kReward][i] = d[kRin][i] = 0.0;
    const Rng r0(0, 0);
    rng_dry.set(i, r0);
    rng_dc.set(i, r0);
    rng_noise.set(i, r0);
    row_outputs(i);
    for (int j = 0; j < kObsDim; ++j) o[j][i] = 0.0f;
  }

  /// Starts row i's next episode (or parks it when its set is exhausted); writes its observation.
  void reset_row(std::size_t i) {
    RowMeta& m = meta[i];
    const int64_t index = set.first + static_cast<int64_t>(i) + m.started * static_cast<int64_t>(N);
    if (set.bounded() && index >= set.first + set.count) {
      park_row(i);
      return;
    }
    ++m.started;
    m.active = 1;
    m.index = index;
    m.step = 0;
    m.cursor = 0;
    m.sum_e = m.max_e = m.ret = 0.0;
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
    paths[i] = generate_path(cfg.path, *prims, k.rmax * cfg.episode_s + 10.0, chi0, p0, ep);
    Rng scn(seed_scn, static_cast<uint64_t>(set.protocol));
    m.spec = draw_scenario(cfg.scenario, set.protocol, steps_per_episode, cfg.dt, scn);

    // steady wind, delay
    const double ws = cfg.wind.enabled ? wind_speed : 0.0;
    d[kWs0][i] = ws * std::cos(wind_dir);
    d[kWs1][i] = ws * std::sin(wind_dir);
    d[kWs2][i] = 0.0;
    m.delay = cfg.delay.enabled ? delay_u * cfg.delay.max_fraction * cfg.dt : 0.0;
    sim.delay[i] = m.delay;

    // Dryden from its stationary law, Δ_C walk, noise stream
    Rng rd(seed_dry, 0);
    if (cfg.dryden.enabled)
      dryden_init_row(dryden, dl, i, rd);
    else
      dryden_zero(dl, i, i + 1);
    rng_dry.set(i, rd);
    Rng rc(seed_dc, 0);
    const double rate[6] = {ac.p.dCX_rate, ac.p.dCY_rate, ac.p.dCZ_rate,
                            ac.p.dCl_rate, ac.p.dCm_rate, ac.p.dCn_rate};
    for (int j = 0; j < 6; ++j) {
      const double mx = k.dc_max[j];
      sim.delta_C[j][i] = rc.uniform(-mx, mx);
      d[kDcT0 + j][i] = rc.uniform(-mx, mx);
      d[kDcS0 + j][i] = cfg.delta_c.enabled
                            ? rc.uniform(cfg.delta_c.speed_min_frac, cfg.delta_c.speed_max_frac) *
                                  rate[j] * cfg.dt
                            : 0.0 * rc.uniform();
    }
    rng_dc.set(i, rc);
    rng_noise.set(i, Rng(seed_noise, 0));

    // reference at τ = 0 and the initial state: trim of the first segment, small offsets
    d[kTau][i] = 0.0;
    load_segment(i, 0);
    const Segment& s0 = paths[i].seg[0];
    const PathPoint pp = evaluate(s0, k.V, 0.0);
    const sim::TrimResult& t = (*prims)[s0.prim].trim;
    sim::StateVector X = t.x;
    const PathConfig& pc = cfg.path;
    X[sim::kPn] = pp.p[0] + pc.start_offset_m * off[0];
    X[sim::kPe] = pp.p[1] + pc.start_offset_m * off[1];
    X[sim::kPd] = pp.p[2] + pc.start_offset_z_m * off[2];
    X[sim::kPsi] = pp.chi - t.chi_minus_psi + pc.start_heading_offset_rad * off[3];
    // air-relative velocity at trim plus the local wind in body axes
    const auto R = sim::rotation_ned_from_body(X[sim::kPhi], X[sim::kTheta], X[sim::kPsi]);
    const double gb[3] = {d[kGu][i], d[kGv][i], d[kGw][i]};
    double wn[3];
    for (int r = 0; r < 3; ++r)
      wn[r] = d[kWs0 + r][i] + R[r][0] * gb[0] + R[r][1] * gb[1] + R[r][2] * gb[2];
    for (int c = 0; c < 3; ++c)
      X[sim::kU + c] += R[0][c] * d[kWs0][i] + R[1][c] * d[kWs1][i] + R[2][c] * d[kWs2][i] + gb[c];
    sim.set_state(i, X);
    sim.set_command(i, t.cmd);
    for (int r = 0; r < 3; ++r) sim.wind[r][i] = wn[r];
    for (int j = 0; j < 4; ++j) {
      d[kCmd0 + j][i] = t.cmd[j];
      d[kMar0 + j][i] = 1.0;
    }
    double lam[6];
    lambda_at(m.spec, 0, &m.cursor, lam);
    apply_lambda(i, lam);
    row_outputs(i);
    if (cfg.noise.enabled)
      obs_range<true>(i, i + 1, true);
    else
      obs_range<false>(i, i + 1, true);
  }

  // ---- vector phases over rows [b, e) ---------------------------------------------------------

  /// Actions → clipped commands, barrier and rate terms, virtual vehicle, wind in NED.
  void phase_act(std::size_t b, std::size_t e) {
    const Consts c = k;
    double* act[4] = {d[kAct0], d[kAct1], d[kAct2], d[kAct3]};
    double* cmd[4] = {d[kCmd0], d[kCmd1], d[kCmd2], d[kCmd3]};
    double* mar[4] = {d[kMar0], d[kMar1], d[kMar2], d[kMar3]};
    double* ref[4] = {d[kRefC0], d[kRefC1], d[kRefC2], d[kRefC3]};
    double* scmd[4] = {sim.cmd[0], sim.cmd[1], sim.cmd[2], sim.cmd[3]};
    double* __restrict rin = d[kRin];
    double* __restrict tau = d[kTau];
    const double* __restrict eal = d[kEalong];
    const double* __restrict phi = sim.x[sim::kPhi];
    const double* __restrict th = sim.x[sim::kTheta];
    const double* __restrict psi = sim.x[sim::kPsi];
    const double* ws[3] = {d[kWs0], d[kWs1], d[kWs2]};
    const double* g[3] = {d[kGu], d[kGv], d[kGw]};
    double* wind[3] = {sim.wind[0], sim.wind[1], sim.wind[2]};
#pragma omp simd
    for (std::size_t i = b; i < e; ++i) {
      double rate = 0.0, barrier = 0.0;
#pragma GCC unroll 4
      for (int j = 0; j < 4; ++j) {
        const double a = vm::clip(act[j][i], -1.0, 1.0);
        const double r = ref[j][i];
        const double u = vm::clip(r + a * c.s[j], c.lo[j], c.hi[j]);
        const double du = (u - cmd[j][i]) * c.inv_s[j];
        rate += du * du;
        const double ma = (c.hi[j] - u) / (c.hi[j] - r), mb = (u - c.lo[j]) / (r - c.lo[j]);
        const double m = vm::min(vm::max(0.0, ma), vm::max(0.0, mb));
        barrier += vm::log(m + c.eps);
        mar[j][i] = m;
        cmd[j][i] = u;
        scmd[j][i] = u;
      }
      rin[i] = c.k3 * barrier - c.k4 * rate;
      tau[i] += c.dt * vm::clip(1.0 + c.ks * eal[i] / c.V, c.rmin, c.rmax);
      // gusts are body-axis: wind_ned = steady + R_Ib g
      const double cf = vm::cos(phi[i]), sf = vm::sin(phi[i]);
      const double ct = vm::cos(th[i]), st = vm::sin(th[i]);
      const double cp = vm::cos(psi[i]), sp = vm::sin(psi[i]);
      const double g0 = g[0][i], g1 = g[1][i], g2 = g[2][i];
      wind[0][i] =
          ws[0][i] + ct * cp * g0 + (sf * st * cp - cf * sp) * g1 + (cf * st * cp + sf * sp) * g2;
      wind[1][i] =
          ws[1][i] + ct * sp * g0 + (sf * st * sp + cf * cp) * g1 + (cf * st * sp - sf * cp) * g2;
      wind[2][i] = ws[2][i] - st * g0 + sf * ct * g1 + cf * ct * g2;
    }
  }

  /// Δ_C: a walk towards a target at the episode's speed; on arrival the step's candidate (one
  /// uniform per channel, drawn every step) becomes the next target.
  void phase_delta_c(std::size_t b, std::size_t e) {
    uint64_t* __restrict s0 = rng_dc.s[0];
    uint64_t* __restrict s1 = rng_dc.s[1];
    uint64_t* __restrict s2 = rng_dc.s[2];
    uint64_t* __restrict s3 = rng_dc.s[3];
    // one channel per pass: the four stream words are carried through the six passes in order
    for (int j = 0; j < 6; ++j) {
      const double mx = k.dc_max[j];
      double* __restrict val = sim.delta_C[j];
      double* __restrict tgt = d[kDcT0 + j];
      const double* __restrict spd = d[kDcS0 + j];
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

  /// Rows whose τ left their segment move to the segment holding τ (scalar, rare).
  void phase_segments(std::size_t b, std::size_t e) {
    const double* tau = d[kTau];
    const double* end = d[kSegEnd];
    for (std::size_t i = b; i < e; ++i) {
      if (tau[i] >= end[i]) load_segment(i, find_segment(paths[i], tau[i], meta[i].seg));
    }
  }

  /// Reference at τ, path error, tracking reward (true state), noisy measurements, observation.
  template <bool kNoise>
  void obs_range(std::size_t b, std::size_t e, bool reward_too) {
    if (cfg.reward.mode == "sparse")
      obs_loop<kNoise, true>(b, e, reward_too);
    else
      obs_loop<kNoise, false>(b, e, reward_too);
  }

  /// The observation kernel: loop-invariant pointers as members, one row per call (a function
  /// called from the simd loop, so its unrolled inner loops and local arrays vectorise).
  template <bool kNoise, bool kSparse>
  struct ObsKernel {
    Consts c;
    const double* X[12];
    const double* va;
    const double* fb[3];
    const double* vn[3];
    float* O[kObsDim];
    uint64_t *s0, *s1, *s2, *s3;
    const double *tau, *t0, *x0, *y0, *z0, *chi0, *sin0, *cos0, *kap, *invk, *turn, *Vh, *Vz, *cg,
        *sg;
    const double *rphi, *rth, *rp, *rq, *rr, *rcmp;
    const double* rc[4];
    const double* rf[3];
    const double* cmd[4];
    const double* mar[4];
    const double* rin;
    double *pref0, *pref1, *pref2, *chiref, *tan0, *tan1, *tan2, *perr, *eal, *rew;

    explicit ObsKernel(const Impl& m) : c(m.k) {
      for (int j = 0; j < 12; ++j) X[j] = m.sim.x[j];
      va = m.sim.airspeed;
      for (int j = 0; j < 3; ++j) {
        fb[j] = m.sim.f_body[j];
        vn[j] = m.sim.v_ned[j];
        rf[j] = m.d[kRefF0 + j];
      }
      for (int j = 0; j < kObsDim; ++j) O[j] = m.o[j];
      s0 = m.rng_noise.s[0], s1 = m.rng_noise.s[1], s2 = m.rng_noise.s[2], s3 = m.rng_noise.s[3];
      double* const* A = m.d;
      tau = A[kTau], t0 = A[kSegT0], x0 = A[kSegX0], y0 = A[kSegY0], z0 = A[kSegZ0];
      chi0 = A[kSegChi0], sin0 = A[kSegSin0], cos0 = A[kSegCos0], kap = A[kSegKappa];
      invk = A[kSegInvK], turn = A[kSegTurn], Vh = A[kSegVh], Vz = A[kSegVz], cg = A[kSegCg];
      sg = A[kSegSg];
      rphi = A[kRefPhi], rth = A[kRefTheta], rp = A[kRefP], rq = A[kRefQ], rr = A[kRefR];
      rcmp = A[kRefCmp];
      for (int j = 0; j < 4; ++j) {
        rc[j] = A[kRefC0 + j];
        cmd[j] = A[kCmd0 + j];
        mar[j] = A[kMar0 + j];
      }
      rin = A[kRin];
      pref0 = A[kPref0], pref1 = A[kPref1], pref2 = A[kPref2], chiref = A[kChiRef];
      tan0 = A[kTan0], tan1 = A[kTan1], tan2 = A[kTan2];
      perr = A[kPathErr], eal = A[kEalong], rew = A[kReward];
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
      // reference point at τ (closed-form helix; a straight when turn = 0)
      const double s = tau[i] - t0[i];
      const double chr = chi0[i] + kap[i] * Vh[i] * s;
      const double sc = vm::sin(chr), cc = vm::cos(chr);
      const double xs = x0[i] + Vh[i] * s * cos0[i], ys = y0[i] + Vh[i] * s * sin0[i];
      const double xt = x0[i] + (sc - sin0[i]) * invk[i], yt = y0[i] - (cc - cos0[i]) * invk[i];
      const double px = xs + turn[i] * (xt - xs), py = ys + turn[i] * (yt - ys);
      const double pz = z0[i] + Vz[i] * s;
      const double t0x = cg[i] * cc, t0y = cg[i] * sc, t0z = -sg[i];
      pref0[i] = px, pref1[i] = py, pref2[i] = pz, chiref[i] = chr;
      tan0[i] = t0x, tan1[i] = t0y, tan2[i] = t0z;
      // true state and errors
      const double phi = X[sim::kPhi][i], th = X[sim::kTheta][i], psi = X[sim::kPsi][i];
      const double ex = X[sim::kPn][i] - px, ey = X[sim::kPe][i] - py, ez = X[sim::kPd][i] - pz;
      const double pe = vm::sqrt(ex * ex + ey * ey + ez * ez);
      perr[i] = pe;
      eal[i] = t0x * ex + t0y * ey + t0z * ez;
      const double chi = vm::atan2(vn[1][i], vn[0][i]);
      double track;
      {
        const double cf = vm::cos(phi), sf = vm::sin(phi), ct = vm::cos(th), st = vm::sin(th);
        const double cp = vm::cos(psi), sp = vm::sin(psi);
        // R_Ibᵀ e (rows of R_Ib: [ct cp, sf st cp − cf sp, cf st cp + sf sp], ...)
        const double bx = ct * cp * ex + ct * sp * ey - st * ez;
        const double by =
            (sf * st * cp - cf * sp) * ex + (sf * st * sp + cf * cp) * ey + sf * ct * ez;
        const double bz =
            (cf * st * cp + sf * sp) * ex + (cf * st * sp - sf * cp) * ey + cf * ct * ez;
        const double e0 = X[sim::kP][i] - rp[i], e1 = X[sim::kQ][i] - rq[i],
                     e2 = X[sim::kR][i] - rr[i], e3 = vm::wrap(phi - rphi[i]), e4 = th - rth[i],
                     e5 = vm::wrap(chi - chr);
        track = term(0, e0) + term(1, e1) + term(2, e2) + term(3, e3) + term(4, e4) + term(5, e5) +
                term(6, bx) + term(7, by) + term(8, bz);
      }
      rew[i] = track + c.input_weight * rin[i];
      // measurements: 14 normals from the row's noise stream
      double n0 = 0, n1 = 0, n2 = 0, n3 = 0, n4 = 0, n5 = 0, n6 = 0, n7 = 0, n8 = 0, n9 = 0,
             n10 = 0, n11 = 0, n12 = 0, n13 = 0;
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
      const double mva = va[i] + c.sig[3] * n3;
      const double mphi = phi + c.sig[4] * n4, mth = th + c.sig[5] * n5, mpsi = psi + c.sig[6] * n6;
      const double mchi = chi + c.sig[7] * n7;
      const double mx = ex + c.sig[8] * n8, my = ey + c.sig[9] * n9, mz = ez + c.sig[10] * n10;
      const double cf = vm::cos(mphi), sf = vm::sin(mphi), ct = vm::cos(mth), st = vm::sin(mth);
      const double cp = vm::cos(mpsi), sp = vm::sin(mpsi);
      const double bx = ct * cp * mx + ct * sp * my - st * mz;
      const double by =
          (sf * st * cp - cf * sp) * mx + (sf * st * sp + cf * cp) * my + sf * ct * mz;
      const double bz =
          (cf * st * cp + sf * sp) * mx + (cf * st * sp - sf * cp) * my + cf * ct * mz;
      const double* ks = c.inv_obs;
      O[kObsP][i] = vm::obs_clip(mp - rp[i], ks[kObsP]);
      O[kObsQ][i] = vm::obs_clip(mq - rq[i], ks[kObsQ]);
      O[kObsR][i] = vm::obs_clip(mr - rr[i], ks[kObsR]);
      O[kObsVa][i] = vm::obs_clip(mva - c.V, ks[kObsVa]);
      O[kObsPhi][i] = vm::obs_clip(vm::wrap(mphi - rphi[i]), ks[kObsPhi]);
      O[kObsTheta][i] = vm::obs_clip(mth - rth[i], ks[kObsTheta]);
      O[kObsPsi][i] = vm::obs_clip(vm::wrap(mpsi - (chr - rcmp[i])), ks[kObsPsi]);
      O[kObsXb][i] = vm::obs_clip(bx, ks[kObsXb]);
      O[kObsYb][i] = vm::obs_clip(by, ks[kObsYb]);
      O[kObsZb][i] = vm::obs_clip(bz, ks[kObsZb]);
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
      O[kObsSinChi][i] = vm::obs_clip(vm::sin(mchi), 1.0);
      O[kObsCosChi][i] = vm::obs_clip(vm::cos(mchi), 1.0);
      O[kObsSinChiErr][i] = vm::obs_clip(vm::sin(mchi - chr), 1.0);
      O[kObsCosChiErr][i] = vm::obs_clip(vm::cos(mchi - chr), 1.0);
    }
  };

  template <bool kNoise, bool kSparse>
  void obs_loop(std::size_t b, std::size_t e, bool) {
    const ObsKernel<kNoise, kSparse> kern(*this);
#pragma omp simd
    for (std::size_t i = b; i < e; ++i) kern.row(i);
  }

  // ---- the scalar end of a step ---------------------------------------------------------------

  void write_row(std::size_t i, const StepOutputs& out) const {
    if (out.obs) {
      float* r = out.obs + i * kObsDim;
      for (int j = 0; j < kObsDim; ++j) r[j] = o[j][i];
    }
    if (out.lam) {
      float* r = out.lam + i * kLamDim;
      for (int j = 0; j < kLamDim; ++j) r[j] = static_cast<float>(d[kLam0 + j][i]);
    }
  }

  void phase_finish(std::size_t b, std::size_t e, const StepOutputs& out) {
    const double path_limit = train ? cfg.termination.path_error_m : HUGE_VAL;
    const std::size_t eN = std::min(e, N);
    for (std::size_t i = b; i < eN; ++i) {
      RowMeta& m = meta[i];
      if (!m.active) {
        if (out.reward) out.reward[i] = 0.0f;
        if (out.terminated) out.terminated[i] = 0;
        if (out.truncated) out.truncated[i] = 0;
        if (sim.nonfinite[i]) park_row(i);
        write_row(i, out);
        continue;
      }
      ++m.step;
      const double pe = d[kPathErr][i], va = sim.airspeed[i];
      double r = d[kReward][i];
      // the observation is a function of these: all finite => every entry finite
      const double chk = pe + r + va + sim.f_body[0][i] + sim.f_body[1][i] + sim.f_body[2][i] +
                         sim.v_ned[0][i] + sim.v_ned[1][i] + sim.v_ned[2][i];
      const bool bad = sim.nonfinite[i] || !std::isfinite(chk);
      int32_t cause = kRunning;
      if (bad)
        cause = kNonfinite;
      else if (va < cfg.termination.airspeed_min_mps || va > cfg.termination.airspeed_max_mps)
        cause = kAirspeed;
      else if (pe > path_limit)
        cause = kPathError;
      else if (m.step >= steps_per_episode)
        cause = kTimeLimit;
      if (bad) {
        r = 0.0;
        ++m.nonfinite;
      } else {
        m.sum_e += pe;
        m.max_e = std::max(m.max_e, pe);
      }
      m.ret += r;
      if (out.reward) out.reward[i] = static_cast<float>(r);
      if (out.terminated) out.terminated[i] = cause != kRunning && cause != kTimeLimit;
      if (out.truncated) out.truncated[i] = cause == kTimeLimit;
      // λ of the next step (the failure inputs change only at events)
      double lam[6];
      lambda_at(m.spec, m.step, &m.cursor, lam);
      bool same = true;
      for (int j = 0; j < 6; ++j) same = same && lam[j] == d[kLam0 + j][i];
      if (!same) apply_lambda(i, lam);
      if (cause == kRunning) {
        write_row(i, out);
        continue;
      }
      // ended: final observation, episode summary, next episode
      if (out.final_obs) {
        float* fr = out.final_obs + i * kObsDim;
        for (int j = 0; j < kObsDim; ++j) fr[j] = bad ? 0.0f : o[j][i];
      }
      if (out.final_lam) {
        float* fr = out.final_lam + i * kLamDim;
        for (int j = 0; j < kLamDim; ++j) fr[j] = static_cast<float>(lam[j]);
      }
      EpisodeInfo& info = pending[i];
      info.row = static_cast<int64_t>(i);
      info.index = m.index;
      info.ep_return = m.ret;
      info.length = m.step;
      const int64_t good = m.step - (bad ? 1 : 0);
      info.mpe = good > 0 ? m.sum_e / static_cast<double>(good) : 0.0;
      info.maxpe = m.max_e;
      info.cause = cause_name(cause);
      info.scenario = to_string(m.spec.scenario);
      info.actuator = actuator_name(m.spec.actuator);
      info.lam_bar = m.spec.lam_bar;
      has_pending[i] = 1;
      m.cause = cause;
      if (!final_snaps.empty()) final_snaps[i] = snapshot_of(*this, i);
      reset_row(i);
      write_row(i, out);
    }
    // padding rows: keep them finite
    for (std::size_t i = std::max(b, N); i < e; ++i)
      if (sim.nonfinite[i]) park_row(i);
  }

  // ---- the step of one worker slice -----------------------------------------------------------

  void step_slice(std::size_t b, std::size_t e, const float* actions, const StepOutputs& out,
                  bool prof) {
    using clock = std::chrono::steady_clock;
    double t_act = 0, t_sim = 0, t_dist = 0, t_ref = 0, t_obs = 0, t_fin = 0;
    for (std::size_t cb = b; cb < e; cb += kChunk) {
      const std::size_t ce = std::min(e, cb + kChunk);
      auto t = prof ? clock::now() : clock::time_point{};
      auto lap = [&](double& acc) {
        if (!prof) return;
        const auto now = clock::now();
        acc += std::chrono::duration<double>(now - t).count();
        t = now;
      };
      // 1. actions (rows past N keep action 0)
      const std::size_t ceN = std::min(ce, N);
      for (std::size_t i = cb; i < ceN; ++i)
        for (int j = 0; j < 4; ++j) d[kAct0 + j][i] = actions[i * 4 + j];
      phase_act(cb, ce);
      lap(t_act);
      // 2. dynamics
      sim.step_slice(cb, ce);
      lap(t_sim);
      // 3. disturbances for the next step
      if (cfg.dryden.enabled) dryden_step(dryden, dl, rng_dry, cb, ce);
      if (cfg.delta_c.enabled) phase_delta_c(cb, ce);
      lap(t_dist);
      phase_segments(cb, ce);
      lap(t_ref);
      // 4. reward and observation
      if (cfg.noise.enabled)
        obs_range<true>(cb, ce, true);
      else
        obs_range<false>(cb, ce, true);
      lap(t_obs);
      // 5. outputs, episode ends
      phase_finish(cb, ce, out);
      lap(t_fin);
    }
    if (prof) {
      prof_acc[0] += t_act;
      prof_acc[1] += t_sim;
      prof_acc[2] += t_dist;
      prof_acc[3] += t_ref;
      prof_acc[4] += t_obs;
      prof_acc[5] += t_fin;
    }
  }
  double prof_acc[6] = {0, 0, 0, 0, 0, 0};

  void collect() {
    for (std::size_t i = 0; i < N; ++i)
      if (has_pending[i]) {
        finished.push_back(pending[i]);
        has_pending[i] = 0;
      }
  }
};

// ---- public API ---------------------------------------------------------------------------------

FlightVecEnv::FlightVecEnv(const EnvConfig& cfg, const sim::Aircraft& aircraft,
                           const FlightEnvOptions& opt)
    : impl_(std::make_unique<Impl>(cfg, aircraft, opt)) {}

FlightVecEnv::FlightVecEnv(const EnvConfig& cfg, const FlightEnvOptions& opt)
    : FlightVecEnv(cfg, sim::load_aircraft(cfg.aircraft), opt) {}

FlightVecEnv::~FlightVecEnv() = default;

int FlightVecEnv::num_envs() const { return static_cast<int>(impl_->N); }

void FlightVecEnv::reset(const StepOutputs& out) {
  Impl& m = *impl_;
  for (std::size_t i = 0; i < m.N; ++i) {
    m.meta[i] = RowMeta{};
    m.has_pending[i] = 0;
  }
  m.finished.clear();
  m.pool->parallel_for(
      m.P,
      [&](int, std::size_t b, std::size_t e) {
        const std::size_t eN = std::min(e, m.N);
        for (std::size_t i = b; i < eN; ++i) {
          m.reset_row(i);
          m.write_row(i, out);
          if (out.reward) out.reward[i] = 0.0f;
          if (out.terminated) out.terminated[i] = 0;
          if (out.truncated) out.truncated[i] = 0;
        }
      },
      L);
}

void FlightVecEnv::step(const float* actions, const StepOutputs& out) {
  Impl& m = *impl_;
  const bool prof = m.profiling;
  const auto t0 = std::chrono::steady_clock::now();
  m.pool->parallel_for(
      m.P,
      [&](int w, std::size_t b, std::size_t e) {
        m.step_slice(b, e, actions, out, prof && w == 0);
      },
      L);
  m.collect();
  if (prof) {
    m.prof.total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++m.prof.steps;
  }
}

std::vector<EpisodeInfo> FlightVecEnv::take_finished() {
  std::vector<EpisodeInfo> out;
  out.swap(impl_->finished);
  impl_->finished.reserve(2 * impl_->N);
  return out;
}

namespace {
template <class T>
void put(std::string& s, const T* p, std::size_t n) {
  s.append(reinterpret_cast<const char*>(p), n * sizeof(T));
}
template <class T>
void get(const std::string& s, std::size_t& at, T* p, std::size_t n) {
  const std::size_t bytes = n * sizeof(T);
  if (at + bytes > s.size()) throw CheckpointError("FlightVecEnv::load_state: truncated state");
  std::memcpy(static_cast<void*>(p), s.data() + at, bytes);
  at += bytes;
}
constexpr uint64_t kStateMagic = 0x48595045524E5632ULL;  // "HYPERNV2": the set's seed is saved
}  // namespace

std::string FlightVecEnv::save_state() const {
  const Impl& m = *impl_;
  std::string s;
  const uint64_t head[4] = {kStateMagic, m.N, m.P, static_cast<uint64_t>(kNumD)};
  put(s, head, 4);
  const int64_t set[4] = {static_cast<int64_t>(m.set.protocol), static_cast<int64_t>(m.set.seed),
                          m.set.first, m.set.count};
  put(s, set, 4);
  put(s, static_cast<const double*>(m.dbuf.get()), kNumD * m.P);
  put(s, static_cast<const uint64_t*>(m.ubuf.get()), kNumU * m.P);
  put(s, static_cast<const float*>(m.fbuf.get()), kObsDim * m.P);
  put(s, m.meta.data(), m.P);
  put(s, m.paths.data(), m.P);
  const std::string simst = m.sim.save_state();
  const uint64_t n = simst.size();
  put(s, &n, 1);
  s += simst;
  return s;
}

void FlightVecEnv::load_state(const std::string& blob) {
  Impl& m = *impl_;
  std::size_t at = 0;
  uint64_t head[4];
  get(blob, at, head, 4);
  if (head[0] != kStateMagic || head[1] != m.N || head[2] != m.P || head[3] != kNumD)
    throw CheckpointError("FlightVecEnv::load_state: state is for a different environment (rows " +
                          std::to_string(head[1]) + ", expected " + std::to_string(m.N) + ")");
  int64_t set[4];
  get(blob, at, set, 4);
  m.set = EpisodeSet{static_cast<Protocol>(set[0]), static_cast<uint64_t>(set[1]), set[2], set[3]};
  get(blob, at, static_cast<double*>(m.dbuf.get()), kNumD * m.P);
  get(blob, at, static_cast<uint64_t*>(m.ubuf.get()), kNumU * m.P);
  get(blob, at, static_cast<float*>(m.fbuf.get()), kObsDim * m.P);
  get(blob, at, m.meta.data(), m.P);
  get(blob, at, m.paths.data(), m.P);
  uint64_t n = 0;
  get(blob, at, &n, 1);
  if (at + n != blob.size()) throw CheckpointError("FlightVecEnv::load_state: bad simulator state");
  m.sim.load_state(blob.substr(at, n));
  // outputs depend on state and held inputs only: recompute them row by row as after a step
  for (std::size_t i = 0; i < m.P; ++i) m.row_outputs(i);
  m.finished.clear();
  std::fill(m.has_pending.begin(), m.has_pending.end(), 0);
}

void FlightVecEnv::set_episodes(const EpisodeSet& set) { impl_->set = set; }
const EpisodeSet& FlightVecEnv::episodes() const { return impl_->set; }

bool FlightVecEnv::row_active(int row) const { return impl_->meta[row].active != 0; }

bool FlightVecEnv::all_done() const {
  for (std::size_t i = 0; i < impl_->N; ++i)
    if (impl_->meta[i].active) return false;
  return true;
}

RowSnapshot FlightVecEnv::snapshot(int row) const {
  return snapshot_of(*impl_, static_cast<std::size_t>(row));
}

RowSnapshot snapshot_of(const FlightVecEnv::Impl& m, std::size_t i) {
  RowSnapshot s;
  const RowMeta& r = m.meta[i];
  s.active = r.active != 0;
  s.episode = r.index;
  s.step = r.step;
  s.time_s = static_cast<double>(r.step) * m.cfg.dt;
  s.tau_s = m.d[kTau][i];
  s.x = m.sim.state(i);
  for (int j = 0; j < 4; ++j) {
    s.cmd[j] = m.d[kCmd0 + j][i];
    s.cmd_ref[j] = m.d[kRefC0 + j][i];
  }
  s.airspeed = m.sim.airspeed[i];
  s.alpha = m.sim.alpha[i];
  s.beta = m.sim.beta[i];
  for (int j = 0; j < 3; ++j) {
    s.f_body[j] = m.sim.f_body[j][i];
    s.v_ned[j] = m.sim.v_ned[j][i];
    s.p_ref[j] = m.d[kPref0 + j][i];
    s.wind_steady[j] = m.d[kWs0 + j][i];
  }
  s.gust_body = {m.d[kGu][i], m.d[kGv][i], m.d[kGw][i]};
  s.chi = std::atan2(s.v_ned[1], s.v_ned[0]);
  s.chi_ref = m.d[kChiRef][i];
  s.psi_ref = s.chi_ref - m.d[kRefCmp][i];
  s.phi_ref = m.d[kRefPhi][i];
  s.theta_ref = m.d[kRefTheta][i];
  s.omega_ref = {m.d[kRefP][i], m.d[kRefQ][i], m.d[kRefR][i]};
  s.kappa = m.d[kSegKappa][i];
  s.gamma = std::atan2(m.d[kSegSg][i], m.d[kSegCg][i]);
  s.segment = r.seg;
  s.path_error = m.d[kPathErr][i];
  s.e_along = m.d[kEalong][i];
  for (int j = 0; j < kLamDim; ++j) s.lam[j] = m.d[kLam0 + j][i];
  for (int j = 0; j < 6; ++j) s.delta_C[j] = m.sim.delta_C[j][i];
  s.delay = r.delay;
  s.reward = m.d[kReward][i];
  for (int j = 0; j < kObsDim; ++j) s.obs[j] = m.o[j][i];
  return s;
}

void FlightVecEnv::set_capture_final(bool on) {
  impl_->final_snaps.assign(on ? impl_->N : 0, RowSnapshot{});
}
const RowSnapshot& FlightVecEnv::final_snapshot(int row) const {
  if (impl_->final_snaps.empty()) throw Error("final_snapshot: call set_capture_final(true) first");
  return impl_->final_snaps[static_cast<std::size_t>(row)];
}

const ScenarioSpec& FlightVecEnv::scenario(int row) const { return impl_->meta[row].spec; }
const Path& FlightVecEnv::path(int row) const { return impl_->paths[row]; }
int64_t FlightVecEnv::episode_index(int row) const { return impl_->meta[row].index; }

int64_t FlightVecEnv::nonfinite_resets() const {
  int64_t n = 0;
  for (std::size_t i = 0; i < impl_->N; ++i) n += impl_->meta[i].nonfinite;
  return n;
}

const EnvConfig& FlightVecEnv::config() const { return impl_->cfg; }
const sim::Aircraft& FlightVecEnv::aircraft() const { return impl_->ac; }
const std::shared_ptr<const PrimitiveTable>& FlightVecEnv::primitives() const {
  return impl_->prims;
}
const sim::BatchSim& FlightVecEnv::batch() const { return impl_->sim; }

void FlightVecEnv::set_profiling(bool on) {
  impl_->profiling = on;
  impl_->prof = StepProfile{};
  for (double& a : impl_->prof_acc) a = 0.0;
}

StepProfile FlightVecEnv::profile() const {
  StepProfile p = impl_->prof;
  p.act = impl_->prof_acc[0];
  p.sim = impl_->prof_acc[1];
  p.disturb = impl_->prof_acc[2];
  p.reference = impl_->prof_acc[3];
  p.obs = impl_->prof_acc[4];
  p.finish = impl_->prof_acc[5];
  return p;
}

}  // namespace hyperrl::env
