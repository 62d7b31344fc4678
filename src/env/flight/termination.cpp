// Termination stage (docs/model.md §8 Termination and episode metrics): a row ends on a non-finite
// state or output, an airspeed out of range, ground contact, a path error over the limit (training
// only) or the time limit; its finite steps' path errors give MPE and MaxPE, and their flight
// diagnostics (departure flag, α and V_r extremes, error parts, along-path wind) the episode's. The
// failure vector of the next step follows the episode's scenario (docs/model.md §5); ended rows
// report and reset.
#include <algorithm>
#include <cmath>

#include "stages.h"

namespace hyperrl::env::flight {
namespace {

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
    case kGround:
      return "ground";
    case kBounds:
      return "bounds";
    default:
      return "running";
  }
}

/// One finite step of row i into its episode's diagnostics.
void add_diag(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim, std::size_t i,
              EpisodeDiag& g) {
  const double va = sim.airspeed[i], al = sim.alpha[i];
  g.min_va = std::min(g.min_va, va);
  g.max_alpha = std::max(g.max_alpha, al);
  g.alpha_run = al > m.stall.alpha ? g.alpha_run + 1 : 0;
  if (g.alpha_run >= m.departure_steps || va < m.stall.V_stall) g.departed = 1;
  // p − p_ref in the reference's axes: tangent t̂ = (cos γ cos χ, cos γ sin χ, −sin γ), horizontal
  // normal n̂ = (−sin χ, cos χ, 0) and b̂ = t̂ × n̂ = (sin γ cos χ, sin γ sin χ, cos γ); cos χ and
  // sin χ come from t̂ (|γ| ≤ 0.21 rad on every primitive, so cos γ ≥ 0.97)
  const double e[3] = {sim.x[sim::kPn][i] - d.p_ref[0][i], sim.x[sim::kPe][i] - d.p_ref[1][i],
                       sim.x[sim::kPd][i] - d.p_ref[2][i]};
  const double sg = d.seg_sin_gamma[i], cg = d.seg_cos_gamma[i];
  const double cc = d.tangent[0][i] / cg, sc = d.tangent[1][i] / cg;
  const double along = d.e_along[i];
  const double cross = -sc * e[0] + cc * e[1];
  const double vert = sg * cc * e[0] + sg * sc * e[1] + cg * e[2];
  g.max_along = std::max(g.max_along, std::fabs(along));
  g.max_cross = std::max(g.max_cross, std::fabs(cross));
  g.max_vert = std::max(g.max_vert, std::fabs(vert));
  const double* t[3] = {d.tangent[0], d.tangent[1], d.tangent[2]};
  double tw = 0.0, tv = 0.0;
  for (int j = 0; j < 3; ++j) {
    tw += t[j][i] * sim.wind[j][i];
    tv += t[j][i] * sim.v_ned[j][i];
  }
  g.peak_tail = std::max(g.peak_tail, tw);
  g.min_dn = std::min(g.min_dn, d.cmd[3][i] - d.ref_cmd[3][i]);
  const double x = tv - m.k.V;
  g.sx += x, g.sy += along, g.sxx += x * x, g.sxy += x * along;
  for (int j = 0; j < 3; ++j) g.smooth[j].add(d.cmd[j][i], m.highpass);
  ++g.n;
}

/// Row i is out of its upset: below the stall angle, at a working airspeed, banked near the
/// segment's trim and inside the training path-error limit (docs/model.md §5, "Upsets").
bool recovered(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim, std::size_t i) {
  const UpsetConfig& u = m.cfg.upset;
  const double dphi = std::remainder(sim.x[sim::kPhi][i] - d.ref_phi[i], 2.0 * M_PI);
  return sim.alpha[i] < m.stall.alpha && sim.airspeed[i] >= u.recovered_airspeed * m.k.V &&
         std::fabs(dphi) <= u.recovered_bank_deg * M_PI / 180.0 &&
         d.path_error[i] <= m.cfg.termination.path_error_m;
}

void write_diag(const EpisodeDiag& g, double dt, EpisodeInfo& info) {
  info.departed = g.departed != 0;
  if (g.n == 0) {                         // no finite step: nothing to report
#define HYPERRL_X(name) info.name = NAN;  // delay_s, upset, recovery_s are the caller's
    HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
    return;
  }
  info.min_airspeed = g.min_va;
  info.max_alpha = g.max_alpha;
  info.max_along = g.max_along;
  info.max_cross = g.max_cross;
  info.max_vertical = g.max_vert;
  info.peak_tailwind = g.peak_tail;
  info.min_throttle = g.min_dn;
  const double n = static_cast<double>(g.n);
  const double vx = g.sxx - g.sx * g.sx / n, cxy = g.sxy - g.sx * g.sy / n;
  info.along_slope = vx > 0.0 ? cxy / vx : NAN;
  info.mean_excess = g.sx / n;
  info.mean_along = g.sy / n;
  info.rate_rms_e = g.smooth[0].rate_rms(dt), info.hf_share_e = g.smooth[0].hf_share();
  info.rate_rms_a = g.smooth[1].rate_rms(dt), info.hf_share_a = g.smooth[1].hf_share();
  info.rate_rms_r = g.smooth[2].rate_rms(dt), info.hf_share_r = g.smooth[2].hf_share();
}

}  // namespace

void finish(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b, std::size_t e,
            const StepOutputs& out) {
  const TerminationConfig& tc = m.cfg.termination;
  const std::size_t eN = std::min(e, m.N);
  for (std::size_t i = b; i < eN; ++i) {
    RowMeta& r = d.meta[i];
    if (!r.active) {
      if (out.reward) out.reward[i] = 0.0f;
      if (out.terminated) out.terminated[i] = 0;
      if (out.truncated) out.truncated[i] = 0;
      if (sim.nonfinite[i]) park_row(m, d, sim, i);
      write_row(m, d, i, out);
      continue;
    }
    ++r.step;
    const double pe = d.path_error[i], va = sim.airspeed[i];
    double rew = d.reward[i];
    // the observation is a function of these: all finite => every entry finite
    const double chk = pe + rew + va + sim.f_body[0][i] + sim.f_body[1][i] + sim.f_body[2][i] +
                       sim.v_ned[0][i] + sim.v_ned[1][i] + sim.v_ned[2][i];
    const bool bad = sim.nonfinite[i] || !std::isfinite(chk);
    // an upset's recovery phase: training's path-error stop moves out until the aircraft is back
    // in normal flight near the path, or the phase's time has passed (docs/model.md §5, "Upsets").
    // The phase is over once it recovered, or from the step after the first at or past recovery_s.
    double limit = m.path_limit;
    const UpsetConfig& u = m.cfg.upset;
    const auto past = [&](int64_t step) {
      return static_cast<double>(step) * m.k.dt >= u.recovery_s;
    };
    if (r.upset != 0 && r.recovered_step < 0 && (r.step == 1 || !past(r.step - 1)) && !bad) {
      if (recovered(m, d, sim, i))
        r.recovered_step = r.step;
      else if (!past(r.step))
        limit = std::max(limit, u.recovery_path_error_m);
    }
    int32_t cause = kRunning;
    if (bad)
      cause = kNonfinite;
    else if (va < tc.airspeed_min_mps || va > tc.airspeed_max_mps)
      cause = kAirspeed;
    else if (std::fabs(sim.x[sim::kP][i]) > tc.rate_max_rad_s ||
             std::fabs(sim.x[sim::kQ][i]) > tc.rate_max_rad_s ||
             std::fabs(sim.x[sim::kR][i]) > tc.rate_max_rad_s || pe > tc.path_error_max_m)
      cause = kBounds;
    else if (tc.ground && sim.x[sim::kPd][i] >= 0.0)
      cause = kGround;
    else if (pe > limit)
      cause = kPathError;
    else if (r.step >= m.steps_per_episode)
      cause = kTimeLimit;
    if (bad) {
      rew = 0.0;
      ++r.nonfinite;
    } else {
      r.err.add(pe);
      add_diag(m, d, sim, i, r.diag);
    }
    r.ret += rew;
    if (out.reward) out.reward[i] = static_cast<float>(rew);
    if (out.terminated) out.terminated[i] = cause != kRunning && cause != kTimeLimit;
    if (out.truncated) out.truncated[i] = cause == kTimeLimit;
    // λ of the next step (the failure inputs change only at events)
    double lam[kLamDim];
    lambda_at(r.spec, r.step, &r.cursor, lam);
    bool same = true;
    for (int j = 0; j < kLamDim; ++j) same = same && lam[j] == d.lam[j][i];
    if (!same) set_failure(m, d, sim, i, lam);
    if (cause == kRunning) {
      write_row(m, d, i, out);
      continue;
    }
    // ended: final observation, episode summary, next episode
    if (out.final_obs) {
      float* fr = out.final_obs + i * kObsDim;
      for (int j = 0; j < kObsDim; ++j) fr[j] = bad ? 0.0f : d.obs[j][i];
    }
    if (out.final_lam) {
      float* fr = out.final_lam + i * kLamDim;
      for (int j = 0; j < kLamDim; ++j) fr[j] = static_cast<float>(lam[j]);
    }
    EpisodeInfo& info = d.pending[i];
    info.row = static_cast<int64_t>(i);
    info.index = r.index;
    info.ep_return = r.ret;
    info.length = r.step;
    // no finite step: a divergence has no path error to score (never 0)
    info.mpe = r.err.count() > 0 ? r.err.mean() : NAN;
    info.maxpe = r.err.count() > 0 ? r.err.max() : NAN;
    info.cause = cause_name(cause);
    info.scenario = to_string(r.spec.scenario);
    info.actuator = actuator_name(r.spec.actuator);
    info.lam_bar = r.spec.lam_bar;
    write_diag(r.diag, m.k.dt, info);
    info.delay_s = r.delay;
    info.upset = r.upset;
    info.recovery_s = r.recovered_step >= 0 ? static_cast<double>(r.recovered_step) * m.k.dt : NAN;
    d.has_pending[i] = 1;
    r.cause = cause;
    if (!d.final_snaps.empty()) d.final_snaps[i] = snapshot(m, d, sim, i);
    reset_row(m, d, sim, i);
    write_row(m, d, i, out);
  }
  // padding rows: keep them finite
  for (std::size_t i = std::max(b, m.N); i < e; ++i)
    if (sim.nonfinite[i]) park_row(m, d, sim, i);
}

}  // namespace hyperrl::env::flight
