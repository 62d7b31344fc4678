// The flight task's layout: names from the tables below, scales from observation.h (the ones the
// env kernels divide by), Λ_train from the scenario config.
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
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"err_p",     "err_q",   "err_r",  "err_va", "err_phi",
                                  "err_theta", "err_psi", "err_xb", "err_yb", "err_zb",
                                  "err_fx",    "err_fy",  "err_fz"};
    // δ_ref^cmd, δ_{k−1}^cmd and the control margin, one per action (kObsRefE.. kObsMarginN)
    for (const char* prefix : {"ref_", "prev_", "margin_"})
      for (const std::string& a : action_names()) n.push_back(prefix + a);
    for (const char* x : {"kappa", "gamma", "err_xn", "err_yn", "err_zn", "sin_chi", "cos_chi",
                          "sin_chi_err", "cos_chi_err"})
      n.push_back(x);
    return n;
  }();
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
