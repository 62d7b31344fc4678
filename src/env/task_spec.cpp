// The flight task's layout: the observation's names and scales from its table (observation.h, the
// one the env kernels index), λ's and the actions' names below, Λ_train from the scenario config.
#include "hyperrl/env/task_spec.h"

#include "hyperrl/env/observation.h"
#include "hyperrl/env/scenario.h"

namespace hyperrl::env {

const std::vector<std::string>& lam_names() {
  static const std::vector<std::string> names = {"fail_Ar", "val_Ar", "fail_Al",
                                                 "val_Al",  "fail_R", "val_R"};
  return names;
}

const std::vector<std::string>& action_names() {
  static const std::vector<std::string> names = {"dE", "dA", "dR", "n"};
  return names;
}

const std::vector<std::string>& obs_names() {
  static const std::vector<std::string> names = {
#define HYPERRL_X(index, name, scale) name,
      HYPERRL_FLIGHT_OBSERVATION(HYPERRL_X)
#undef HYPERRL_X
  };
  return names;
}

std::vector<std::vector<float>> TaskSpec::failure_grid() const {
  std::vector<std::vector<float>> grid;
  grid.push_back(std::vector<float>(lam.size(), 0.0f));  // nominal
  for (std::size_t a = 0; a < actuators.size(); ++a) {
    for (double v : lambda_train) {
      std::vector<float> l(lam.size(), 0.0f);
      l[lam_fail(static_cast<int>(a))] = 1.0f;
      l[lam_val(static_cast<int>(a))] = static_cast<float>(v);
      grid.push_back(l);
    }
  }
  return grid;
}

EnvSpec env_spec(const TaskSpec& t) {
  EnvSpec e;
  e.task = "flight";
  const auto entries = [](const std::vector<TaskEntry>& v) {
    ArraySpec a;
    a.dim = static_cast<int>(v.size());
    for (const TaskEntry& x : v) {
      a.names.push_back(x.name);
      a.scale.push_back(x.scale);
    }
    a.low.assign(v.size(), -1.0);
    a.high.assign(v.size(), 1.0);
    return a;
  };
  e.obs = entries(t.obs);
  e.act = entries(t.act);
  e.lam.dim = t.lam_dim();
  e.lam.names = t.lam;
  e.lam.scale.assign(t.lam.size(), 1.0);
  for (int j = 0; j < t.lam_dim(); ++j) {
    const bool flag = j % 2 == lam_fail(0) % 2;  // (flag, value) per failable surface
    e.lam.low.push_back(flag ? 0.0 : -1.0);
    e.lam.high.push_back(1.0);
  }
#define HYPERRL_X(name) e.info.push_back(#name);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  return e;
}

TaskSpec flight_task_spec(const EnvConfig& cfg, const sim::Aircraft& aircraft) {
  TaskSpec t;
  const std::array<double, kObsDim> obs_scale = obs_scales(cfg.obs_scale, aircraft);
  const std::array<double, kActDim> act_scale = action_scales(aircraft);
  for (int j = 0; j < kObsDim; ++j) t.obs.push_back({obs_names()[j], obs_scale[j]});
  t.lam = lam_names();
  for (int j = 0; j < kActDim; ++j) t.act.push_back({action_names()[j], act_scale[j]});
  t.lambda_train = cfg.scenario.lambda_train;
  for (int a : {kFailRightAileron, kFailLeftAileron, kFailRudder})
    t.actuators.push_back(actuator_name(a));
  return t;
}

TaskSpec flight_task_spec(const std::string& env_file, const std::string& aircraft_file) {
  EnvConfig cfg;
  if (!env_file.empty()) cfg = load_env_config(env_file);
  return flight_task_spec(cfg, aircraft_file.empty()
                                   ? load_aircraft(cfg)
                                   : sim::load_aircraft(aircraft_file, cfg.aircraft_set));
}

}  // namespace hyperrl::env
