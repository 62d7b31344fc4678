// Experiment files compiled into the binary (experiments/quick.yaml, experiments/pendulum.yaml),
// so `hyperrl train` with no file runs the quick experiment on a fresh install.
#pragma once

#include <string>

namespace hyperrl::tasks {

/// The text of experiments/<name>.yaml as it was at build time ("quick", "pendulum"); null if
/// unknown.
const char* embedded_experiment(const std::string& name);

}  // namespace hyperrl::tasks
