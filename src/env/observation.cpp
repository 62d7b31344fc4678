// Observation and action scales (docs/model.md §6 Observation).
#include "hyperrl/env/observation.h"

#include <algorithm>

namespace hyperrl::env {

std::array<double, kObsDim> obs_scales(const ObsScaleConfig& s, const sim::Aircraft& ac) {
  return {
#define HYPERRL_X(index, name, scale) scale,
      HYPERRL_FLIGHT_OBSERVATION(HYPERRL_X)
#undef HYPERRL_X
  };
}

CommandLimits command_limits(const sim::Aircraft& ac) {
  const sim::AircraftParams& q = ac.p;
  return {{-q.dE_max, -q.dA_max, -q.dR_max, std::max(q.n_min, q.n_valid_min)},
          {q.dE_max, q.dA_max, q.dR_max, q.n_max}};
}

std::array<double, kActDim> action_scales(const sim::Aircraft& ac) {
  const CommandLimits l = command_limits(ac);
  return {ac.p.dE_max, ac.p.dA_max, ac.p.dR_max, 0.5 * (l.hi[3] - l.lo[3])};
}

}  // namespace hyperrl::env
