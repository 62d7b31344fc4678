// The flight task spec: one name and scale per index constant of observation.h, λ and action
// names in LamIndex order, the action scales s = (δE_sat, δA_sat, δR_sat, (n_max − n_valid_min)/2),
// the failure grid of Λ_train, and trace columns with the same names; the generic spec the flight
// and Pendulum envs give (against gym's Pendulum-v1 spaces).
#include "hyperrl/env/task_spec.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <set>

#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/pendulum.h"
#include "hyperrl/env/trace.h"

using namespace hyperrl;

TEST_CASE("the task spec names every observation, λ and action entry once, in index order",
          "[unit]") {
  const sim::Aircraft ac = sim::load_aircraft("configs/aircraft/cz150_surrogate.yaml");
  env::EnvConfig cfg;
  cfg.obs_scale.pos_body_m = 12.5;
  const env::TaskSpec t = env::flight_task_spec(cfg, ac);
  REQUIRE(t.obs_dim() == env::kObsDim);
  REQUIRE(t.lam_dim() == env::kLamDim);
  REQUIRE(t.act_dim() == env::kActDim);
  std::set<std::string> names;
  for (const auto& e : t.obs) names.insert(e.name);
  CHECK(names.size() == t.obs.size());
  // Names at their index constants, scales from the config and the aircraft.
  CHECK(t.obs[env::kObsVa].name == "err_va");
  CHECK(t.obs[env::kObsYb].name == "err_yb");
  CHECK(t.obs[env::kObsYb].scale == 12.5);
  CHECK(t.obs[env::kObsRefA].name == "ref_dA");
  CHECK(t.obs[env::kObsPrevN].name == "prev_n");
  CHECK(t.obs[env::kObsPrevN].scale == ac.p.n_max);
  CHECK(t.obs[env::kObsMarginR].name == "margin_dR");
  CHECK(t.obs[env::kObsMarginR].scale == 1.0);
  CHECK(t.obs[env::kObsKappa].name == "kappa");
  CHECK(t.obs[env::kObsZn].name == "err_zn");
  CHECK(t.obs[env::kObsCosChiErr].name == "cos_chi_err");
  CHECK(t.lam[env::kLamFailAl] == "fail_Al");
  CHECK(t.lam[env::kLamValR] == "val_R");
  CHECK(t.act[0].name == "dE");
  CHECK(t.act[0].scale == ac.p.dE_max);
  CHECK(t.act[1].scale == ac.p.dA_max);
  CHECK(t.act[2].scale == ac.p.dR_max);
  // the throttle's scale is half the propeller fit's valid band [40, 150] rev/s
  CHECK(t.act[3].scale == 55.0);
  // The trace columns carry the same action and λ names.
  const std::string& h = env::trace_header();
  CHECK(h.find(",cmd_dE,cmd_dA,cmd_dR,cmd_n,ref_dE,ref_dA,ref_dR,ref_n,") != std::string::npos);
  CHECK(h.find(",lam_fail_Ar,lam_val_Ar,lam_fail_Al,lam_val_Al,lam_fail_R,lam_val_R,") !=
        std::string::npos);
}

TEST_CASE("the failure grid is the nominal λ, then each actuator stuck at each Λ_train value",
          "[unit]") {
  env::EnvConfig cfg;
  cfg.scenario.lambda_train = {-0.5, 0.25};
  const env::TaskSpec t =
      env::flight_task_spec(cfg, sim::load_aircraft("configs/aircraft/cz150_surrogate.yaml"));
  REQUIRE(t.actuators == std::vector<std::string>{"right_aileron", "left_aileron", "rudder"});
  const auto grid = t.failure_grid();
  REQUIRE(grid.size() == 1 + 3 * 2);
  CHECK(grid[0] == std::vector<float>(env::kLamDim, 0.0f));
  CHECK(grid[1] == std::vector<float>{1.0f, -0.5f, 0, 0, 0, 0});
  CHECK(grid[2] == std::vector<float>{1.0f, 0.25f, 0, 0, 0, 0});
  CHECK(grid[3][env::kLamFailAl] == 1.0f);
  CHECK(grid[6] == std::vector<float>{0, 0, 0, 0, 1.0f, 0.25f});
  // The default Λ_train gives 16 vectors.
  CHECK(env::flight_task_spec(env::EnvConfig{}, sim::load_aircraft(cfg.aircraft))
            .failure_grid()
            .size() == 16);
}

TEST_CASE("the envs' specs: the flight layout as the generic spec, Pendulum's as gym's", "[unit]") {
  const sim::Aircraft ac = sim::load_aircraft("configs/aircraft/cz150_surrogate.yaml");
  env::EnvConfig cfg;
  env::FlightEnvOptions o;
  o.num_envs = 2;
  const env::FlightVecEnv flight(cfg, ac, o);
  const env::EnvSpec& f = flight.spec();
  const env::TaskSpec t = env::flight_task_spec(cfg, ac);
  CHECK(f.task == "flight");
  REQUIRE(flight.obs_dim() == env::kObsDim);
  REQUIRE(flight.lam_dim() == env::kLamDim);
  REQUIRE(flight.act_dim() == env::kActDim);
  for (int j = 0; j < env::kObsDim; ++j) {
    CHECK(f.obs.names[j] == t.obs[j].name);
    CHECK(f.obs.low[j] == -1.0);  // entries are clipped to [-1, 1]
    CHECK(f.obs.high[j] == 1.0);
  }
  // the scales are the config's and the aircraft's (docs/model.md §6), not another copy
  CHECK(f.obs.scale[env::kObsVa] == cfg.obs_scale.airspeed_mps);
  CHECK(f.obs.scale[env::kObsZb] == cfg.obs_scale.pos_body_m);
  CHECK(f.obs.scale[env::kObsRefA] == ac.p.dA_max);
  CHECK(f.obs.scale[env::kObsPrevN] == ac.p.n_max);
  CHECK(f.obs.scale[env::kObsMarginR] == 1.0);
  CHECK(f.obs.scale[env::kObsCosChiErr] == 1.0);
  for (int s = 0; s < env::kFailableSurfaces; ++s) {  // a flag in [0, 1], a stuck value in [-1, 1]
    CHECK(f.lam.low[env::lam_fail(s)] == 0.0);
    CHECK(f.lam.low[env::lam_val(s)] == -1.0);
    CHECK(f.lam.high[env::lam_fail(s)] == 1.0);
  }
  CHECK(f.lam.names == env::lam_names());
  // s = (δE_sat, δA_sat, δR_sat, half the propeller's valid band)
  CHECK(f.act.scale[0] == ac.p.dE_max);
  CHECK(f.act.scale[2] == ac.p.dR_max);
  CHECK(f.act.scale[3] == 0.5 * (ac.p.n_max - std::max(ac.p.n_min, ac.p.n_valid_min)));
  std::vector<std::string> diag;
#define HYPERRL_X(name) diag.push_back(#name);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  CHECK(f.info == diag);

  // gym's Pendulum-v1: observation_space Box([-1, -1, -8], [1, 1, 8]), action_space Box(-2, 2)
  const env::PendulumVecEnv pend(3, 1);
  const env::EnvSpec& p = pend.spec();
  CHECK(p.task == "pendulum");
  CHECK(pend.obs_dim() == 3);
  CHECK(pend.lam_dim() == 0);
  CHECK(pend.act_dim() == 1);
  CHECK(p.obs.low == std::vector<double>{-1.0, -1.0, -8.0});
  CHECK(p.obs.high == std::vector<double>{1.0, 1.0, 8.0});
  CHECK(p.act.low == std::vector<double>{-2.0});
  CHECK(p.act.high == std::vector<double>{2.0});
  CHECK(p.info.empty());
}
