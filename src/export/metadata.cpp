// Flight-task deployment metadata: the env's observation layout and scales, the aircraft's action
// scaling (SPEC §3).
#include "hyperrl/export/metadata.h"

#include "hyperrl/env/observation.h"

namespace hyperrl::exporter {

ExportMetadata flight_metadata(const env::EnvConfig& ec, const sim::Aircraft& ac) {
  ExportMetadata m = default_metadata(nn::Dims{env::kObsDim, env::kLamDim, env::kActDim});
  const auto names = env::obs_names();
  const auto scales = env::obs_scales(ec.obs_scale, ac);
  m.obs_names.assign(names.begin(), names.end());
  m.obs_scales.assign(scales.begin(), scales.end());
  m.action_scales = {ac.p.dE_max, ac.p.dA_max, ac.p.dR_max, 0.5 * ac.p.n_max};
  return m;
}

ExportMetadata flight_metadata(const std::string& env_file, const std::string& aircraft_file) {
  env::EnvConfig ec;
  if (!env_file.empty()) ec = env::load_env_config(env_file);
  return flight_metadata(ec,
                         sim::load_aircraft(aircraft_file.empty() ? ec.aircraft : aircraft_file));
}

}  // namespace hyperrl::exporter
