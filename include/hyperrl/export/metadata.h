// The deployment metadata of a task: observation names and scales, failure-vector names and the
// action scaling s, copied from the task's spec (env/vec_env.h's EnvSpec; the flight task's from
// env/task_spec.h) so that export and the env share one layout.
#pragma once

#include "hyperrl/env/env_config.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::exporter {

/// Metadata holding the spec's names and scales.
ExportMetadata task_metadata(const env::EnvSpec& spec);
/// The flight task's (task_metadata(env::env_spec(spec))).
ExportMetadata task_metadata(const env::TaskSpec& spec);

/// Metadata of the flight task for an env config and its aircraft
/// (task_metadata(env::flight_task_spec(env, aircraft))).
ExportMetadata flight_metadata(const env::EnvConfig& env, const sim::Aircraft& aircraft);

}  // namespace hyperrl::exporter
