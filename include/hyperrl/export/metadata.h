// The deployment metadata of the flight task (SPEC §3): observation names and scales and the action
// scaling s = (δE_sat, δA_sat, δR_sat, n_max/2), taken from the environment config and the
// airframe.
#pragma once

#include <string>

#include "hyperrl/env/env_config.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::exporter {

/// Metadata for the 34/6/4 flight task from an env config and its aircraft.
ExportMetadata flight_metadata(const env::EnvConfig& env, const sim::Aircraft& aircraft);

/// The same, loading the env: section of `env_file` ("" for the defaults) and its aircraft file
/// (`aircraft_file` overrides env.aircraft when not empty). Throws config::ConfigError /
/// hyperrl::Error.
ExportMetadata flight_metadata(const std::string& env_file, const std::string& aircraft_file = "");

}  // namespace hyperrl::exporter
