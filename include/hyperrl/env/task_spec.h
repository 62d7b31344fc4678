// The layout of the flight task in one place (docs/model.md §6 Observation, §2 Actuators, failures
// and trim, §5 Scenarios and episode sets): the name and scale of every observation entry, the
// names of the failure vector λ, the names and scales s of the actions, and Λ_train with the
// failure grid built from it. Export metadata, the Lipschitz analysis, `hyperrl info` and `hyperrl
// export` read it; the env kernels use the index constants of observation.h, in the same order.
#pragma once

#include <string>
#include <vector>

#include "hyperrl/env/env_config.h"
#include "hyperrl/env/vec_env.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::env {

/// One entry of an observation or action vector.
struct TaskEntry {
  std::string name;    // short name; trace columns use the same names
  double scale = 1.0;  // observation: raw / scale, then clipped to [-1, 1]; action: s (SI units)
};

/// The flight task's vector layouts, built once from an env config and its aircraft.
struct TaskSpec {
  std::vector<TaskEntry> obs;        // [kObsDim] in ObsIndex order
  std::vector<std::string> lam;      // [kLamDim] in LamIndex order
  std::vector<TaskEntry> act;        // [kActDim]: δ_cmd = δ_ref + clip(a, -1, 1) ⊙ s
  std::vector<double> lambda_train;  // Λ_train: stuck values λ_val of training, fraction of δ_sat
  std::vector<std::string> actuators;  // failable actuators in λ order (a pair fail, val each)

  int obs_dim() const { return static_cast<int>(obs.size()); }
  int lam_dim() const { return static_cast<int>(lam.size()); }
  int act_dim() const { return static_cast<int>(act.size()); }

  /// Failure vectors of Λ_train: the nominal vector (all zeros), then each actuator stuck
  /// (λ_fail = 1) at each value of lambda_train in order; 1 + 3·5 = 16 vectors by default.
  std::vector<std::vector<float>> failure_grid() const;
};

/// The names alone, which do not depend on the config (trace columns use them too):
/// "fail_Ar", "val_Ar", "fail_Al", "val_Al", "fail_R", "val_R" and "dE", "dA", "dR", "n".
const std::vector<std::string>& lam_names();     // [kLamDim]
const std::vector<std::string>& action_names();  // [kActDim]
const std::vector<std::string>& obs_names();     // [kObsDim]

/// The generic spec (vec_env.h) of the flight task: its observation (in [-1, 1], scales), λ (the
/// failure flags in [0, 1], the stuck values in [-1, 1]), the actions (clipped to [-1, 1], scales
/// s) and the diagnostics as its info.
EnvSpec env_spec(const TaskSpec& t);

/// The spec for an env config and the aircraft it flies.
TaskSpec flight_task_spec(const EnvConfig& cfg, const sim::Aircraft& aircraft);

/// The same, loading the env: section of `env_file` ("" for the defaults) and its aircraft file
/// (`aircraft_file` overrides env.aircraft when not empty). Throws config::ConfigError /
/// hyperrl::Error.
TaskSpec flight_task_spec(const std::string& env_file, const std::string& aircraft_file = "");

}  // namespace hyperrl::env
