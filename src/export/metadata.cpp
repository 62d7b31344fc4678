// Deployment metadata from the task spec.
#include "hyperrl/export/metadata.h"

namespace hyperrl::exporter {

ExportMetadata task_metadata(const env::TaskSpec& spec) {
  ExportMetadata m;
  for (const env::TaskEntry& e : spec.obs) {
    m.obs_names.push_back(e.name);
    m.obs_scales.push_back(e.scale);
  }
  m.lam_names = spec.lam;
  for (const env::TaskEntry& e : spec.act) {
    m.action_names.push_back(e.name);
    m.action_scales.push_back(e.scale);
  }
  return m;
}

ExportMetadata flight_metadata(const env::EnvConfig& ec, const sim::Aircraft& ac) {
  return task_metadata(env::flight_task_spec(ec, ac));
}

}  // namespace hyperrl::exporter
