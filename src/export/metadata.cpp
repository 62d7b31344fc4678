// Deployment metadata from the task spec.
#include "hyperrl/export/metadata.h"

namespace hyperrl::exporter {

ExportMetadata task_metadata(const env::EnvSpec& spec) {
  ExportMetadata m;
  m.obs_names = spec.obs.names;
  m.obs_scales = spec.obs.scale;
  m.lam_names = spec.lam.names;
  m.action_names = spec.act.names;
  m.action_scales = spec.act.scale;
  return m;
}

ExportMetadata task_metadata(const env::TaskSpec& spec) {
  return task_metadata(env::env_spec(spec));
}

ExportMetadata flight_metadata(const env::EnvConfig& ec, const sim::Aircraft& ac) {
  return task_metadata(env::flight_task_spec(ec, ac));
}

}  // namespace hyperrl::exporter
