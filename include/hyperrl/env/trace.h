// Per-step episode traces as CSV (one format for `hyperrl simulate`, `fly` and `eval`'s worst
// cases): time, path clock, true state, command, reference, air data, path error, λ, gusts, wind,
// Δ_C, reward.
#pragma once

#include <string>

#include "hyperrl/env/flight_env.h"

namespace hyperrl::env {

/// The CSV header line (with the trailing newline).
const std::string& trace_header();
/// One CSV line (with the trailing newline) for a row snapshot.
std::string trace_row(const RowSnapshot& s);

}  // namespace hyperrl::env
