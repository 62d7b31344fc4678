// The failure-severity levels (configs/env/severity/level*.yaml, docs/model.md §5): each is a
// valid environment; every stuck case of its λ sets trims at every path corner of its path sets
// (the trim solver's own limits: surfaces, propeller, |β| <= 15°, α below the stall blend), with
// the elevator short of the environment's stop; and the levels only grow harder.
#include <catch2/catch.hpp>
#include <string>

#include "hyperrl/core/error.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/trim.h"

using namespace hyperrl;

namespace {

struct LevelTrims {
  int trims = 0;
  int idle_descents = 0;     // corners whose trim would need less than idle thrust
  double max_beta = 0;       // rad, over every stuck-rudder trim
  double min_elevator = 0;   // rad, the most nose-up trim elevator
  double elevator_stop = 0;  // rad
};

LevelTrims level_trims(int level) {
  const env::EnvConfig cfg =
      env::load_env_config(std::string(HYPERRL_SOURCE_DIR) + "/configs/env/severity/level" +
                           std::to_string(level) + ".yaml");
  const sim::Aircraft ac = env::load_aircraft(cfg);
  LevelTrims out;
  out.elevator_stop =
      sim::elevator_trimming(ac, cfg.elevator_stop_alpha * sim::stall_point(ac).alpha);
  std::vector<double> lambdas = cfg.scenario.lambda_train;
  lambdas.insert(lambdas.end(), cfg.scenario.lambda_eval.begin(), cfg.scenario.lambda_eval.end());
  for (const sim::TrimMode mode : {sim::TrimMode::kStuckRightAileron,
                                   sim::TrimMode::kStuckLeftAileron, sim::TrimMode::kStuckRudder})
    for (const double lam : lambdas)
      for (const double kappa : cfg.path.kappa_set)
        for (const double gamma : cfg.path.gamma_set) {
          sim::TrimRequest req;
          req.airspeed = cfg.path.airspeed_mps;
          req.kappa = kappa;
          req.gamma = gamma;
          req.mode = mode;
          req.stuck_lambda = lam;
          try {
            const sim::TrimResult t = sim::solve_trim(ac, req);
            ++out.trims;
            if (mode == sim::TrimMode::kStuckRudder)
              out.max_beta = std::max(out.max_beta, std::abs(t.beta));
            out.min_elevator = std::min(out.min_elevator, t.cmd[0]);
          } catch (const SolverError& e) {
            // The one kind of miss allowed, at every level alike: the steepest descent in a turn,
            // where the stuck rudder's sideslip leaves less drag to burn than idle gives. The
            // aircraft flies it a little faster than V; nothing about control authority.
            const std::string what = e.what();
            INFO(what);
            REQUIRE(gamma == cfg.path.gamma_set.front());
            REQUIRE(mode == sim::TrimMode::kStuckRudder);
            REQUIRE(what.find("propeller speed n = -") != std::string::npos);
            ++out.idle_descents;
          }
        }
  return out;
}

}  // namespace

TEST_CASE("failure-severity levels: every stuck case trims inside the limits, harder each level",
          "[env]") {
  double prev_beta = 0, prev_elevator = 0;
  for (int level = 0; level <= 3; ++level) {
    INFO("level " << level);
    const LevelTrims t = level_trims(level);
    // 3 surfaces x 14 λ values x 20 corners, all but a few idle-thrust descents
    CHECK(t.trims + t.idle_descents == 3 * 14 * 20);
    CHECK(t.idle_descents <= 6);
    CHECK(t.max_beta <= 15.0 * M_PI / 180.0);
    CHECK(t.min_elevator > t.elevator_stop + 2.0 * M_PI / 180.0);  // 2° of nose-up left
    CHECK(t.max_beta >= prev_beta);
    CHECK(t.min_elevator <= prev_elevator);
    prev_beta = t.max_beta;
    prev_elevator = t.min_elevator;
  }
  CHECK(prev_beta > 14.0 * M_PI / 180.0);  // the hardest level is at the sideslip limit
}

TEST_CASE("failure-severity levels: the flutter grows from level to level", "[env]") {
  double prev_dur = 0, prev_width = 0, prev_hold = 1e9;
  for (int level = 0; level <= 3; ++level) {
    INFO("level " << level);
    const env::FlutterConfig f =
        env::load_env_config(std::string(HYPERRL_SOURCE_DIR) + "/configs/env/severity/level" +
                             std::to_string(level) + ".yaml")
            .scenario.flutter;
    CHECK(f.duration_max_s > prev_dur);
    CHECK(f.half_width > prev_width);
    CHECK(f.hold_max_s < prev_hold);
    prev_dur = f.duration_max_s, prev_width = f.half_width, prev_hold = f.hold_max_s;
  }
  CHECK(prev_width == 0.5);  // λ̄ ± 0.5 at |λ̄| = 0.5: the full travel
}
