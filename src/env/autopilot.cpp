// The classical autopilot's control law (docs/autopilot.md): the inputs from the observation, the
// feed-forward trims, and the loops that turn them into actions.
#include "hyperrl/env/autopilot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "autopilot_models.h"
#include "hyperrl/core/error.h"

namespace hyperrl::env {

using namespace autopilot_detail;

Autopilot::Autopilot(const EnvConfig& cfg, const sim::Aircraft& ac, bool failure_aware,
                     const AutopilotDesign& design)
    : ac_(ac), design_(design), aware_(failure_aware), dt_(cfg.dt), V_(cfg.path.airspeed_mps) {
  sim::TrimRequest req;
  req.airspeed = V_;
  lin_ = linearize(ac_, sim::solve_trim(ac_, req));
  gains_ = design_gains(lin_, design_);
  const sim::StallPoint sp = sim::stall_point(ac_);
  V_stall_ = sp.V_stall;
  CL_max_ = sp.CL_max;
  dE_stop_ = sim::elevator_trimming(ac_, design_.alpha_margin * sp.alpha);
  scale_ = obs_scales(cfg.obs_scale, ac_);
  act_scale_ = action_scales(ac_);
  limits_ = command_limits(ac_);
}

void Autopilot::start(const uint8_t* first, int n) {
  if (static_cast<int>(rows_.size()) != n) rows_.assign(static_cast<std::size_t>(n), ApState{});
  for (int i = 0; i < n; ++i)
    if (first == nullptr || first[i]) rows_[static_cast<std::size_t>(i)] = ApState{};
}

ApInputs Autopilot::inputs(const float* o) const {
  const auto v = [&](int j) {
    return static_cast<double>(o[j]) * scale_[static_cast<std::size_t>(j)];
  };
  ApInputs in;
  in.e_p = v(kObsP);
  in.e_q = v(kObsQ);
  in.e_r = v(kObsR);
  in.e_V = v(kObsVa);
  in.e_phi = v(kObsPhi);
  in.e_theta = v(kObsTheta);
  in.e_h = -v(kObsZn);  // the NED down error, negated
  in.e_fy = v(kObsFy);
  in.e_fz = v(kObsFz);
  for (int j = 0; j < 4; ++j) in.ref[static_cast<std::size_t>(j)] = v(kObsRefE + j);
  in.kappa = v(kObsKappa);
  in.gamma = v(kObsGamma);
  const double chi = std::atan2(o[kObsSinChi], o[kObsCosChi]);
  in.e_chi = std::atan2(o[kObsSinChiErr], o[kObsCosChiErr]);
  const double chi_ref = chi - in.e_chi;
  in.e_y = -std::sin(chi_ref) * v(kObsXn) + std::cos(chi_ref) * v(kObsYn);
  return in;
}

std::tuple<int, int, int, int> Autopilot::ff_key(const float* lam, std::pair<int, int> seg) const {
  if (aware_ && lam != nullptr)
    for (int a = 0; a < kFailableSurfaces; ++a)
      if (lam[lam_fail(a)] > 0.5f)
        return {a, static_cast<int>(std::lround(lam[lam_val(a)] * 32)), seg.first, seg.second};
  return {-1, 0, 0, 0};
}

std::array<double, 4> Autopilot::feed_forward(const std::tuple<int, int, int, int>& key) {
  const auto [mode, lam32, kk, kg] = key;
  if (mode < 0) return {};
  std::lock_guard<std::mutex> lock(ff_mutex_);
  if (auto it = ff_.find(key); it != ff_.end()) return it->second;
  std::array<double, 4> ff{};
  try {
    sim::TrimRequest req;
    req.airspeed = V_;
    req.kappa = kk * 1e-4;
    req.gamma = kg * 1e-4;
    const sim::TrimResult nominal = sim::solve_trim(ac_, req);
    req.mode = mode == 0   ? sim::TrimMode::kStuckRightAileron
               : mode == 1 ? sim::TrimMode::kStuckLeftAileron
                           : sim::TrimMode::kStuckRudder;
    req.stuck_lambda = lam32 / 32.0;
    const sim::TrimResult stuck = sim::solve_trim(ac_, req, {}, &nominal);
    sim::Command c = stuck.cmd;
    if (mode == 0) c[sim::kCmdA] = stuck.x[sim::kDAl];  // the free aileron carries the command
    if (mode == 1) c[sim::kCmdA] = stuck.x[sim::kDAr];
    if (mode == 2) c[sim::kCmdR] = nominal.cmd[sim::kCmdR];  // the stuck rudder ignores it
    for (std::size_t j = 0; j < 4; ++j) ff[j] = c[j] - nominal.cmd[j];
  } catch (const std::exception&) {
    ff = {};  // no trim with that surface stuck there: feedback alone
  }
  ff_.emplace(key, ff);
  return ff;
}

std::pair<double, double> Autopilot::reference_trim(std::pair<int, int> key) {
  std::lock_guard<std::mutex> lock(ff_mutex_);
  if (auto it = ref_trim_.find(key); it != ref_trim_.end()) return it->second;
  // no trim there (the env would not fly such a segment): level flight's
  std::pair<double, double> r{0.0, lin_.trim.specific_force[2]};
  try {
    sim::TrimRequest req;
    req.airspeed = V_;
    req.kappa = key.first * 1e-4;
    req.gamma = key.second * 1e-4;
    const sim::TrimResult t = sim::solve_trim(ac_, req);
    r = {t.phi, t.specific_force[2]};
  } catch (const std::exception&) {
  }
  ref_trim_.emplace(key, r);
  return r;
}

std::array<double, 4> Autopilot::law(const ApInputs& in, const float* lam, ApState& st) {
  const AutopilotGains& g = gains_;
  const AutopilotDesign& d = design_;
  const bool ail_stuck = aware_ && lam && (lam[kLamFailAr] > 0.5f || lam[kLamFailAl] > 0.5f);
  const bool rud_stuck = aware_ && lam && lam[kLamFailR] > 0.5f;
  const std::pair<int, int> seg{static_cast<int>(std::lround(in.kappa * 1e4)),
                                static_cast<int>(std::lround(in.gamma * 1e4))};
  if (seg != st.seg) {
    st.seg = seg;
    st.seg_trim = reference_trim(seg);
  }
  if (const auto key = ff_key(lam, seg); key != st.ff_key) {
    st.ff_key = key;
    st.ff = feed_forward(key);
  }
  const std::array<double, 4>& ff = st.ff;
  // the offsets each channel may take: the environment's action box and the command limits
  std::array<double, 4> lo{}, hi{};
  for (std::size_t j = 0; j < 4; ++j) {
    lo[j] = std::max(limits_.lo[j] - in.ref[j], -act_scale_[j]);
    hi[j] = std::min(limits_.hi[j] - in.ref[j], act_scale_[j]);
  }
  // the elevator stop (nose-up is the sign of −a_θ3's elevator: negative here)
  if (lin_.a_theta3 < 0)
    lo[0] = std::min(std::max(lo[0], dE_stop_ - in.ref[0]), hi[0]);
  else
    hi[0] = std::max(std::min(hi[0], dE_stop_ - in.ref[0]), lo[0]);
  // lateral: L1 guidance -> roll -> aileron (Park, Deyst & How 2004): the point L1 ahead on the
  // path is seen at η = e_χ + asin(e_y / L1) off the velocity; the lateral acceleration
  // 2 V² / L1 sin η towards it is flown as a bank about the reference's
  const double v_meas = std::max(V_ + in.e_V, 1.0);
  const double eta =
      clamp(in.e_chi + std::asin(clamp(in.e_y / d.l1_m, -1.0, 1.0)), -kPi / 2, kPi / 2);
  const double dphi_raw = -std::atan(2 * v_meas * v_meas / (kG * d.l1_m) * std::sin(eta));
  // limits around the reference bank, and on the bank itself
  const auto [phi_ref, fz_ref] = st.seg_trim;
  const double c = V_stall_ * V_stall_ / (v_meas * v_meas) / d.lift_margin;
  const double bank_max = std::min(d.bank_max, c >= 1.0 ? 0.0 : std::acos(c));
  const double dphi_lo = std::min(0.0, std::max(-d.phi_max, -bank_max - phi_ref));
  const double dphi_hi = std::max(0.0, std::min(d.phi_max, bank_max - phi_ref));
  const double dphi_c = clamp(dphi_raw, dphi_lo, dphi_hi);
  const double ail_gain = ail_stuck ? 2.0 : 1.0;  // one aileron left: half the roll authority
  const double dA = ff[1] + ail_gain * (g.kp_phi * (dphi_c - in.e_phi) - g.kd_phi * in.e_p);
  // rudder: sideslip from the lateral specific force, yaw-rate feedback, integral of β̂
  const double beta = in.e_fy / lin_.fy_beta;
  const double dR =
      rud_stuck ? 0.0 : ff[2] - g.k_beta * beta - g.k_r * in.e_r - g.ki_beta * st.i_beta;
  // longitudinal: altitude -> pitch -> elevator; airspeed -> propeller speed
  const double dtheta_raw = -g.kp_h * in.e_h - g.ki_h * st.i_h;
  const double dtheta_c = clamp(dtheta_raw, -d.theta_max, d.theta_max);
  // lift protection on the accelerometer's lift coefficient
  const double qbar_S = 0.5 * ac_.p.rho * v_meas * v_meas * ac_.p.S;
  const double cl_hat = -ac_.p.mass * (fz_ref + in.e_fz) / qbar_S;
  const double cl_excess = std::max(0.0, cl_hat - d.lift_margin * CL_max_);
  const double nose_down = lin_.a_theta3 < 0 ? 1.0 : -1.0;  // the sign of a nose-down elevator
  const double dE = ff[0] + g.kp_theta * (dtheta_c - in.e_theta) - g.kd_theta * in.e_q +
                    nose_down * d.cl_gain * cl_excess;
  const double dn = ff[3] - g.kp_V * in.e_V - g.ki_V * st.i_V;
  std::array<double, 4> u{dE, dA, dR, dn};
  // rate limits, then the limits
  const std::array<double, 4> rate{d.surface_rate, d.surface_rate, d.surface_rate, d.throttle_rate};
  for (std::size_t j = 0; j < 4; ++j) {
    if (!std::isfinite(u[j])) u[j] = 0.0;  // a non-finite input never reaches the surfaces
    if (!st.fresh) u[j] = clamp(u[j], st.last[j] - rate[j] * dt_, st.last[j] + rate[j] * dt_);
    u[j] = clamp(u[j], lo[j], hi[j]);
  }
  // anti-windup: an integrator moves only while the output it drives is not saturated in the
  // direction it would push (conditional integration), and its term stays inside its limit
  const auto integrate = [&](double& i, double e, double ki, bool at_hi, bool at_lo, double limit) {
    const double push = -e * ki;  // the output is ... − ki ∫e
    if ((push > 0 && at_hi) || (push < 0 && at_lo)) return;
    const double bound = std::abs(ki) > 0 ? limit / std::abs(ki) : 0.0;
    i = clamp(i + e * dt_, -bound, bound);
  };
  const double eps = 1e-9;
  const auto up = [&](std::size_t j) { return u[j] >= hi[j] - eps; };
  const auto down = [&](std::size_t j) { return u[j] <= lo[j] + eps; };
  // the roll command reaches the aileron with the sign of k_pφ, the pitch command the elevator
  // with the sign of k_pθ
  const bool e_pos = g.kp_theta > 0;
  if (cl_excess == 0.0)
    integrate(st.i_h, in.e_h, g.ki_h, dtheta_raw >= d.theta_max - eps || (e_pos ? up(0) : down(0)),
              dtheta_raw <= -d.theta_max + eps || (e_pos ? down(0) : up(0)), d.theta_max);
  integrate(st.i_V, in.e_V, g.ki_V, up(3), down(3), act_scale_[3]);
  if (!rud_stuck) integrate(st.i_beta, beta, g.ki_beta, up(2), down(2), act_scale_[2]);
  st.last = u;
  st.fresh = false;
  return u;
}

void Autopilot::act(const float* obs, const float* lam, int n, float* actions) {
  if (static_cast<int>(rows_.size()) != n) start(nullptr, n);
  for (int i = 0; i < n; ++i) {
    const float* o = obs + static_cast<std::ptrdiff_t>(i) * kObsDim;
    const float* l = lam ? lam + static_cast<std::ptrdiff_t>(i) * kLamDim : nullptr;
    const std::array<double, 4> u = law(inputs(o), l, rows_[static_cast<std::size_t>(i)]);
    for (std::size_t j = 0; j < 4; ++j)
      actions[static_cast<std::ptrdiff_t>(i) * kActDim + static_cast<std::ptrdiff_t>(j)] =
          static_cast<float>(clamp(u[j] / act_scale_[j], -1.0, 1.0));
  }
}

}  // namespace hyperrl::env
