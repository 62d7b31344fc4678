// Observation and action scales (docs/model.md §6 Observation).
#include "hyperrl/env/observation.h"

#include <algorithm>

namespace hyperrl::env {

std::array<double, kObsDim> obs_scales(const ObsScaleConfig& s, const sim::Aircraft& ac) {
  std::array<double, kObsDim> k{};
  k[kObsP] = k[kObsQ] = k[kObsR] = s.omega_radps;
  k[kObsVa] = s.airspeed_mps;
  k[kObsPhi] = s.phi_rad;
  k[kObsTheta] = s.theta_rad;
  k[kObsPsi] = s.psi_rad;
  k[kObsXb] = k[kObsYb] = k[kObsZb] = s.pos_body_m;
  k[kObsFx] = k[kObsFy] = k[kObsFz] = s.f_mps2;
  const double cmd[4] = {ac.p.dE_max, ac.p.dA_max, ac.p.dR_max, ac.p.n_max};
  for (int j = 0; j < 4; ++j) {
    k[kObsRefE + j] = cmd[j];
    k[kObsPrevE + j] = cmd[j];
    k[kObsMarginE + j] = 1.0;
  }
  k[kObsKappa] = s.kappa_inv_m;
  k[kObsGamma] = s.gamma_rad;
  k[kObsXn] = k[kObsYn] = k[kObsZn] = s.pos_ned_m;
  k[kObsSinChi] = k[kObsCosChi] = k[kObsSinChiErr] = k[kObsCosChiErr] = 1.0;
  return k;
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
