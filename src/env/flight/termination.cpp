// Termination stage (docs/model.md §8 Termination and episode metrics): a row ends on a non-finite
// state or output, an airspeed out of range, a path error over the limit (training only) or the
// time limit; its finite steps' path errors give MPE and MaxPE. The failure vector of the next
// step follows the episode's scenario (docs/model.md §5); ended rows report and reset.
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
    default:
      return "running";
  }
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
      write_row(d, i, out);
      continue;
    }
    ++r.step;
    const double pe = d.path_error[i], va = sim.airspeed[i];
    double rew = d.reward[i];
    // the observation is a function of these: all finite => every entry finite
    const double chk = pe + rew + va + sim.f_body[0][i] + sim.f_body[1][i] + sim.f_body[2][i] +
                       sim.v_ned[0][i] + sim.v_ned[1][i] + sim.v_ned[2][i];
    const bool bad = sim.nonfinite[i] || !std::isfinite(chk);
    int32_t cause = kRunning;
    if (bad)
      cause = kNonfinite;
    else if (va < tc.airspeed_min_mps || va > tc.airspeed_max_mps)
      cause = kAirspeed;
    else if (pe > m.path_limit)
      cause = kPathError;
    else if (r.step >= m.steps_per_episode)
      cause = kTimeLimit;
    if (bad) {
      rew = 0.0;
      ++r.nonfinite;
    } else {
      r.err.add(pe);
    }
    r.ret += rew;
    if (out.reward) out.reward[i] = static_cast<float>(rew);
    if (out.terminated) out.terminated[i] = cause != kRunning && cause != kTimeLimit;
    if (out.truncated) out.truncated[i] = cause == kTimeLimit;
    // λ of the next step (the failure inputs change only at events)
    double lam[6];
    lambda_at(r.spec, r.step, &r.cursor, lam);
    bool same = true;
    for (int j = 0; j < 6; ++j) same = same && lam[j] == d.lam[j][i];
    if (!same) set_failure(m, d, sim, i, lam);
    if (cause == kRunning) {
      write_row(d, i, out);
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
    info.mpe = r.err.mean();
    info.maxpe = r.err.max();
    info.cause = cause_name(cause);
    info.scenario = to_string(r.spec.scenario);
    info.actuator = actuator_name(r.spec.actuator);
    info.lam_bar = r.spec.lam_bar;
    d.has_pending[i] = 1;
    r.cause = cause;
    if (!d.final_snaps.empty()) d.final_snaps[i] = snapshot(m, d, sim, i);
    reset_row(m, d, sim, i);
    write_row(d, i, out);
  }
  // padding rows: keep them finite
  for (std::size_t i = std::max(b, m.N); i < e; ++i)
    if (sim.nonfinite[i]) park_row(m, d, sim, i);
}

}  // namespace hyperrl::env::flight
