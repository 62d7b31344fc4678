// Failure scenarios (docs/model.md §5; paper §III-B, §IV-A, §IV-C): nominal, stuck from the start,
// stuck at an onset, and flutter (evaluation only), the training mixture and the evaluation
// protocols, and the failure vector λ = [fail_Ar, val_Ar, fail_Al, val_Al, fail_R, val_R] over
// time.
#pragma once

#include <cstdint>
#include <string>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/sim/dynamics.h"

namespace hyperrl::env {

enum class Scenario : int32_t { kNominal = 0, kStuckStart = 1, kStuckOnset = 2, kFlutter = 3 };
/// "nominal", "stuck_start", "stuck_onset", "flutter".
std::string to_string(Scenario s);

/// Failed actuator in λ order (-1: none).
enum FailActuator : int32_t {
  kFailNone = -1,
  kFailRightAileron = 0,
  kFailLeftAileron = 1,
  kFailRudder = 2
};
/// "none", "right_aileron", "left_aileron", "rudder".
std::string actuator_name(int fail_actuator);
/// The simulator actuator of a failed actuator (kActAr, kActAl, kActR).
sim::ActuatorIndex actuator_index(int fail_actuator);

constexpr int kMaxFlutterHolds = 64;
constexpr int64_t kNever = INT64_MAX;

/// One episode's failure history (plain data).
struct ScenarioSpec {
  Scenario scenario = Scenario::kNominal;
  int32_t actuator = kFailNone;  // FailActuator
  double lam_bar = 0;            // stuck value, or flutter centre λ̄, fraction of δ_sat
  int64_t onset_step = kNever;   // first failed step
  int64_t end_step = kNever;     // first nominal step after a flutter
  int32_t holds = 0;             // flutter: number of piecewise-constant holds
  int32_t unused = 0;
  int64_t hold_start[kMaxFlutterHolds] = {};  // step at which hold j starts
  double hold_value[kMaxFlutterHolds] = {};   // λ_val of hold j
};

/// Draws the failure history of one episode of `protocol` (episode_steps long) from `rng`:
/// train = mixture over Λ_train; static = stuck at onset over Λ_eval; flutter; nominal.
/// Actuators are uniform over the three, onsets uniform in {1, ..., ⌊onset_max_fraction·steps⌋}.
ScenarioSpec draw_scenario(const ScenarioConfig& cfg, Protocol protocol, int64_t episode_steps,
                           double dt, Rng& rng);

/// λ at `step` (6 entries). `cursor` is the caller's flutter hold index, advanced monotonically
/// (start it at 0 for each episode).
void lambda_at(const ScenarioSpec& s, int64_t step, int32_t* cursor, double lam[kLamDim]);

}  // namespace hyperrl::env
