// Observation layout names and scales (docs/model.md §6 Observation).
#include "hyperrl/env/observation.h"

namespace hyperrl::env {

const std::array<std::string, kObsDim>& obs_names() {
  static const std::array<std::string, kObsDim> names = {
      "err_p",     "err_q",     "err_r",     "err_va",   "err_phi",     "err_theta",  "err_psi",
      "err_xb",    "err_yb",    "err_zb",    "err_fx",   "err_fy",      "err_fz",     "ref_de",
      "ref_da",    "ref_dr",    "ref_n",     "prev_de",  "prev_da",     "prev_dr",    "prev_n",
      "margin_de", "margin_da", "margin_dr", "margin_n", "kappa",       "gamma",      "err_xn",
      "err_yn",    "err_zn",    "sin_chi",   "cos_chi",  "sin_chi_err", "cos_chi_err"};
  return names;
}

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

}  // namespace hyperrl::env
