// Per-step episode traces as CSV (one format for `hyperrl simulate`, `fly` and `eval`'s worst
// cases): time, path clock, true state, command, reference, air data, path error, λ, gusts, wind,
// Δ_C, reward.
#pragma once

#include <ostream>
#include <string>

#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"

namespace hyperrl::env {

/// The CSV header line (with the trailing newline).
const std::string& trace_header();
/// One CSV line (with the trailing newline) for a row snapshot.
std::string trace_row(const RowSnapshot& s);

/// A run_episodes observer that writes row 0 of `env` to `out`: the header and the state after
/// reset, then one line per step (the episode's last step from the snapshot taken before the
/// auto-reset). For one-row runs of one episode; `env` and `out` must outlive the run.
StepObserver trace_writer(FlightVecEnv& env, std::ostream& out);

}  // namespace hyperrl::env
