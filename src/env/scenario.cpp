// Failure scenarios: the training mixture, the evaluation protocols and the flutter generator
// (docs/model.md §5; paper §IV-A/§IV-C).
#include "hyperrl/env/scenario.h"

#include <algorithm>
#include <cmath>

#include "hyperrl/core/error.h"

namespace hyperrl::env {

std::string to_string(Scenario s) {
  switch (s) {
    case Scenario::kNominal:
      return "nominal";
    case Scenario::kStuckStart:
      return "stuck_start";
    case Scenario::kStuckOnset:
      return "stuck_onset";
    case Scenario::kFlutter:
      return "flutter";
  }
  return "?";
}

std::string actuator_name(int a) {
  switch (a) {
    case kFailRightAileron:
      return "right_aileron";
    case kFailLeftAileron:
      return "left_aileron";
    case kFailRudder:
      return "rudder";
    default:
      return "none";
  }
}

sim::ActuatorIndex actuator_index(int a) {
  switch (a) {
    case kFailRightAileron:
      return sim::kActAr;
    case kFailLeftAileron:
      return sim::kActAl;
    default:
      return sim::kActR;
  }
}

ScenarioSpec draw_scenario(const ScenarioConfig& cfg, Protocol protocol, int64_t steps, double dt,
                           Rng& rng) {
  // a fixed draw pattern: kind, actuator, value, onset, then the flutter holds
  const double u_kind = rng.uniform();
  const uint64_t actuator = rng.below(3);
  const double u_lam = rng.uniform();
  const int64_t onset_span =
      std::max<int64_t>(1, static_cast<int64_t>(std::floor(cfg.onset_max_fraction * steps)));
  const int64_t onset = 1 + static_cast<int64_t>(rng.below(static_cast<uint64_t>(onset_span)));

  ScenarioSpec s;
  auto pick = [&](const std::vector<double>& set) {
    std::size_t k = static_cast<std::size_t>(u_lam * static_cast<double>(set.size()));
    return set[std::min(k, set.size() - 1)];
  };
  switch (protocol) {
    case Protocol::kNominal:
      return s;
    case Protocol::kTrain:
      if (u_kind < cfg.p_nominal) return s;
      s.scenario = u_kind < cfg.p_nominal + cfg.p_stuck_start ? Scenario::kStuckStart
                                                              : Scenario::kStuckOnset;
      s.actuator = static_cast<int32_t>(actuator);
      s.lam_bar = pick(cfg.lambda_train);
      s.onset_step = s.scenario == Scenario::kStuckStart ? 0 : onset;
      return s;
    case Protocol::kStatic:
      s.scenario = Scenario::kStuckOnset;
      s.actuator = static_cast<int32_t>(actuator);
      s.lam_bar = pick(cfg.lambda_eval);
      s.onset_step = onset;
      return s;
    case Protocol::kFlutter: {
      const FlutterConfig& f = cfg.flutter;
      s.scenario = Scenario::kFlutter;
      s.actuator = static_cast<int32_t>(actuator);
      s.lam_bar = pick(cfg.lambda_eval);
      s.onset_step = onset;
      const int64_t duration =
          std::max<int64_t>(1, std::llround(rng.uniform(f.duration_min_s, f.duration_max_s) / dt));
      s.end_step = onset + duration;
      // piecewise-constant holds from the onset; the last is cut at the flutter end
      int64_t t = onset;
      while (t < s.end_step && s.holds < kMaxFlutterHolds) {
        const int64_t hold =
            std::max<int64_t>(1, std::llround(rng.uniform(f.hold_min_s, f.hold_max_s) / dt));
        const double val =
            std::clamp(rng.uniform(s.lam_bar - f.half_width, s.lam_bar + f.half_width), -1.0, 1.0);
        s.hold_start[s.holds] = t;
        s.hold_value[s.holds] = val;
        ++s.holds;
        t += hold;
      }
      return s;
    }
  }
  return s;
}

void lambda_at(const ScenarioSpec& s, int64_t step, int32_t* cursor, double lam[kLamDim]) {
  for (int k = 0; k < kLamDim; ++k) lam[k] = 0.0;
  if (s.actuator < 0 || step < s.onset_step || step >= s.end_step) return;
  double val = s.lam_bar;
  if (s.scenario == Scenario::kFlutter) {
    int32_t c = cursor ? *cursor : 0;
    while (c + 1 < s.holds && step >= s.hold_start[c + 1]) ++c;
    while (c > 0 && step < s.hold_start[c]) --c;
    if (cursor) *cursor = c;
    val = s.hold_value[c];
  }
  lam[lam_fail(s.actuator)] = 1.0;
  lam[lam_val(s.actuator)] = val;
}

}  // namespace hyperrl::env
