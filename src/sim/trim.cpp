// Trim solver (docs/model.md §2; the CZ-150 surrogate report §4.1 and its reference trim solver):
// damped Newton on a central-difference Jacobian, a Levenberg–Marquardt step when the Jacobian is
// singular, and continuation from straight-and-level when a direct solve fails.
#include "hyperrl/sim/trim.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "hyperrl/core/error.h"
#include "model_impl.h"

namespace hyperrl::sim {
namespace {

using Z = std::array<double, 7>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat7 = Eigen::Matrix<double, 7, 7>;

constexpr double kRadToDeg = 57.29577951308232;

/// Stuck deflection of the mode's actuator, rad.
double stuck_value(const Aircraft& ac, const TrimRequest& r) {
  switch (r.mode) {
    case TrimMode::kStuckRightAileron:
    case TrimMode::kStuckLeftAileron:
      return r.stuck_lambda * ac.p.dA_max;
    case TrimMode::kStuckRudder:
      return r.stuck_lambda * ac.p.dR_max;
    default:
      return 0.0;
  }
}

/// Unknowns -> (α, β, φ, θ, actuators [δE, δA_l, δA_r, δR, n]) per mode (trimlib.unpack).
void unpack(const Aircraft& ac, const TrimRequest& r, const Z& z, double& al, double& be,
            double& ph, double& th, double* act) {
  const double sv = stuck_value(ac, r);
  switch (r.mode) {
    case TrimMode::kNominal:
      al = z[0], ph = z[1], th = z[2], be = 0.0;
      act[0] = z[3], act[1] = z[4], act[2] = z[4], act[3] = z[5], act[4] = z[6];
      break;
    case TrimMode::kStuckRightAileron:
      al = z[0], ph = z[1], th = z[2], be = 0.0;
      act[0] = z[3], act[1] = z[4], act[2] = sv, act[3] = z[5], act[4] = z[6];
      break;
    case TrimMode::kStuckLeftAileron:
      al = z[0], ph = z[1], th = z[2], be = 0.0;
      act[0] = z[3], act[1] = sv, act[2] = z[4], act[3] = z[5], act[4] = z[6];
      break;
    case TrimMode::kStuckRudder:
      al = z[0], be = z[1], ph = z[2], th = z[3];
      act[0] = z[4], act[1] = z[5], act[2] = z[5], act[3] = sv, act[4] = z[6];
      break;
  }
}

/// The 17-state at trim (trimlib.state_from), ψ = 0 and position 0.
StateVector trim_state(const Aircraft& ac, const TrimRequest& r, const Z& z) {
  double al, be, ph, th, act[5];
  unpack(ac, r, z, al, be, ph, th, act);
  const double V = r.airspeed;
  const double psid = r.kappa * V * std::cos(r.gamma);
  StateVector x{};
  x[kU] = V * std::cos(al) * std::cos(be);
  x[kV] = V * std::sin(be);
  x[kW] = V * std::sin(al) * std::cos(be);
  x[kPhi] = ph;
  x[kTheta] = th;
  x[kP] = -psid * std::sin(th);
  x[kQ] = psid * std::sin(ph) * std::cos(th);
  x[kR] = psid * std::cos(ph) * std::cos(th);
  for (int a = 0; a < 5; ++a) x[kDE + a] = act[a];
  return x;
}

Vec7 residual_vec(const Aircraft& ac, const TrimRequest& r, const Z& z) {
  const StateVector x = trim_state(ac, r, z);
  const double wind[3] = {0, 0, 0};
  const double keep[5] = {1, 1, 1, 1, 1};
  const double cmd[4] = {x[kDE], x[kDAl], x[kDR], x[kN]};
  double xd[kStateSize];
  detail::Aux aux;
  detail::derivs<detail::ScalarMath>(ac, x.data(), cmd, wind, r.delta_C.data(), keep, xd, aux);
  Vec7 f;
  f << xd[kU], xd[kV], xd[kW], xd[kP], xd[kQ], xd[kR], xd[kPd] + r.airspeed * std::sin(r.gamma);
  return f;
}

double max_abs(const Vec7& f) {
  return f.allFinite() ? f.cwiseAbs().maxCoeff() : std::numeric_limits<double>::infinity();
}

/// Generic start: lift balance for α, pitch balance for δE, 60 % of n_max.
Z default_guess(const Aircraft& ac, const TrimRequest& r) {
  const AircraftParams& p = ac.p;
  const double qS = 0.5 * p.rho * r.airspeed * r.airspeed * p.S;
  double al = (p.mass * p.g / qS - p.CL_0) / p.CL_alpha;
  al = std::clamp(al, -0.1, 0.15);
  double dE = -(p.Cm_0 + p.Cm_alpha * al) / p.Cm_dE;
  dE = std::clamp(dE, -0.5 * p.dE_max, 0.5 * p.dE_max);
  const double n = p.n_min + 0.6 * (p.n_max - p.n_min);
  const double th = al + r.gamma;
  if (r.mode == TrimMode::kStuckRudder) return {al, 0.0, 0.0, th, dE, 0.0, n};
  return {al, 0.0, th, dE, 0.0, 0.0, n};
}

/// Maps a trim of another mode onto this mode's unknowns (for seeding).
Z z_from_result(const TrimRequest& r, const TrimResult& s) {
  const StateVector& x = s.x;
  switch (r.mode) {
    case TrimMode::kNominal:
      return {s.alpha, s.phi, s.theta, x[kDE], 0.5 * (x[kDAl] + x[kDAr]), x[kDR], x[kN]};
    case TrimMode::kStuckRightAileron:
      return {s.alpha, s.phi, s.theta, x[kDE], x[kDAl], x[kDR], x[kN]};
    case TrimMode::kStuckLeftAileron:
      return {s.alpha, s.phi, s.theta, x[kDE], x[kDAr], x[kDR], x[kN]};
    case TrimMode::kStuckRudder:
      return {s.alpha, s.beta, s.phi, s.theta, x[kDE], 0.5 * (x[kDAl] + x[kDAr]), x[kN]};
  }
  return {};
}

struct NewtonOut {
  Z z;
  double res;
  int iters;
};

/// Damped Newton as trimlib.solve (same Jacobian step and backtracking), with an LM step when the
/// Newton direction is unusable.
NewtonOut newton(const Aircraft& ac, const TrimRequest& r, Z z, const TrimOptions& opt) {
  Vec7 f = residual_vec(ac, r, z);
  int it = 0;
  for (; it < opt.max_iterations; ++it) {
    const double fn0 = max_abs(f);
    if (fn0 < opt.tolerance || !std::isfinite(fn0)) break;
    Mat7 J;
    for (int j = 0; j < 7; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      Z zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      J.col(j) = (residual_vec(ac, r, zp) - residual_vec(ac, r, zm)) / (2 * h);
    }
    Eigen::FullPivLU<Mat7> lu(J);
    Vec7 dz;
    if (lu.isInvertible()) {
      dz = lu.solve(-f);
    } else {
      const double mu = 1e-6 * (J.transpose() * J).diagonal().maxCoeff() + 1e-12;
      dz = (J.transpose() * J + mu * Mat7::Identity()).ldlt().solve(-J.transpose() * f);
    }
    if (!dz.allFinite()) break;
    double lam = 1.0;
    Vec7 ft;
    Z zt;
    for (int k = 0; k < 20; ++k) {
      for (int i = 0; i < 7; ++i) zt[i] = z[i] + lam * dz[i];
      ft = residual_vec(ac, r, zt);
      if ((ft.allFinite() && max_abs(ft) < fn0 * (1 - 1e-4 * lam)) || lam < 1e-3) break;
      lam *= 0.5;
    }
    z = zt;
    f = ft;
    bool finite = true;
    for (double v : z) finite = finite && std::isfinite(v);
    if (!finite) break;
  }
  return {z, max_abs(f), it};
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string case_name(const TrimRequest& r) {
  std::string s = "V = " + fmt(r.airspeed) + " m/s, kappa = " + fmt(r.kappa) +
                  " 1/m, gamma = " + fmt(r.gamma) + " rad";
  if (r.mode != TrimMode::kNominal)
    s += ", " + to_string(r.mode) + " stuck at lambda = " + fmt(r.stuck_lambda);
  bool dc = false;
  for (double v : r.delta_C) dc = dc || v != 0.0;
  if (dc) s += ", with Delta_C";
  return s;
}

/// Fills the reference quantities and checks limits; throws SolverError on violation.
TrimResult finish(const Aircraft& ac, const TrimRequest& r, const NewtonOut& n,
                  const TrimOptions& opt) {
  TrimResult t;
  t.request = r;
  t.x = trim_state(ac, r, n.z);
  double act[5];
  unpack(ac, r, n.z, t.alpha, t.beta, t.phi, t.theta, act);
  t.residual = n.res;
  t.iterations = n.iters;
  t.psi_dot = r.kappa * r.airspeed * std::cos(r.gamma);
  t.cmd = {act[0], r.mode == TrimMode::kStuckRightAileron ? act[1] : act[2], act[3], act[4]};
  AirData air;
  const ForcesMoments fm = forces_moments(ac, t.x, {0, 0, 0}, r.delta_C, &air);
  t.thrust = air.thrust;
  t.torque = air.torque;
  for (int i = 0; i < 3; ++i) t.specific_force[i] = fm.force[i] / ac.p.mass;
  t.velocity_ned = velocity_ned(t.x);
  t.chi_minus_psi = std::atan2(t.velocity_ned[1], t.velocity_ned[0]) - t.x[kPsi];

  const AircraftParams& p = ac.p;
  const std::string where = "no trim at " + case_name(r) + ": ";
  if (!(t.residual < opt.accept))
    throw SolverError(where + "Newton did not converge (residual " + fmt(t.residual) +
                      " after continuation, need < " + fmt(opt.accept) + ")");
  struct Lim {
    const char* name;
    double v, lo, hi;
  };
  const Lim lims[] = {{"elevator dE", act[0], -p.dE_max, p.dE_max},
                      {"left aileron dA_l", act[1], -p.dA_max, p.dA_max},
                      {"right aileron dA_r", act[2], -p.dA_max, p.dA_max},
                      {"rudder dR", act[3], -p.dR_max, p.dR_max},
                      {"propeller speed n", act[4], p.n_min, p.n_max}};
  for (const Lim& l : lims) {
    if (l.v < l.lo || l.v > l.hi)
      throw SolverError(where + l.name + " = " + fmt(l.v) + " is outside its limits [" + fmt(l.lo) +
                        ", " + fmt(l.hi) + "]");
  }
  if (opt.check_validity) {
    if (std::abs(t.beta) > opt.max_beta)
      throw SolverError(where + "sideslip |beta| = " + fmt(std::abs(t.beta) * kRadToDeg) +
                        " deg exceeds the " + fmt(opt.max_beta * kRadToDeg) +
                        " deg validity limit of the linear-beta model");
    const double alpha_lim = p.alpha0 - 4.0 / p.M_blend;
    if (!(t.alpha < alpha_lim))
      throw SolverError(where + "alpha = " + fmt(t.alpha) + " rad is in the stall blend (limit " +
                        fmt(alpha_lim) + " rad)");
  }
  return t;
}

}  // namespace

std::string to_string(TrimMode mode) {
  switch (mode) {
    case TrimMode::kNominal:
      return "nominal";
    case TrimMode::kStuckRightAileron:
      return "right_aileron";
    case TrimMode::kStuckLeftAileron:
      return "left_aileron";
    case TrimMode::kStuckRudder:
      return "rudder";
  }
  return "?";
}

std::array<double, 7> trim_residual(const Aircraft& ac, const TrimRequest& req, const Z& z) {
  const Vec7 f = residual_vec(ac, req, z);
  return {f[0], f[1], f[2], f[3], f[4], f[5], f[6]};
}

TrimResult solve_trim(const Aircraft& ac, const TrimRequest& req, const TrimOptions& opt,
                      const TrimResult* seed) {
  using B = TrimBounds;
  if (!(req.airspeed >= B::airspeed_min && req.airspeed <= B::airspeed_max) ||
      !(std::abs(req.kappa) <= B::kappa_max) || !(std::abs(req.gamma) <= B::gamma_max) ||
      !(std::abs(req.stuck_lambda) <= 1.0))
    throw SolverError("no trim at " + case_name(req) + ": the request must have V in [" +
                      fmt(B::airspeed_min) + ", " + fmt(B::airspeed_max) +
                      "] m/s, |kappa| <= " + fmt(B::kappa_max) +
                      " 1/m, |gamma| <= " + fmt(B::gamma_max) + " rad, |lambda| <= 1");
  // 1) direct solve from the seed (or a generic guess)
  const Z z0 = seed ? z_from_result(req, *seed) : default_guess(ac, req);
  NewtonOut best = newton(ac, req, z0, opt);
  if (!(best.res < opt.accept) && opt.continuation_steps > 0) {
    // 2) continuation: straight-and-level nominal at this V, then walk κ, γ, λ and Δ_C to target
    TrimRequest level;
    level.airspeed = req.airspeed;
    NewtonOut lv = newton(ac, level, default_guess(ac, level), opt);
    if (lv.res < opt.accept) {
      TrimResult prev = finish(
          ac, level, lv, TrimOptions{opt.tolerance, opt.accept, opt.max_iterations, 0, false});
      NewtonOut cur = lv;
      bool ok = true;
      for (int k = 1; k <= opt.continuation_steps && ok; ++k) {
        const double t = double(k) / opt.continuation_steps;
        TrimRequest step = req;
        step.kappa = t * req.kappa;
        step.gamma = t * req.gamma;
        step.stuck_lambda = t * req.stuck_lambda;
        for (int i = 0; i < 6; ++i) step.delta_C[i] = t * req.delta_C[i];
        cur = newton(ac, step, z_from_result(step, prev), opt);
        ok = cur.res < opt.accept;
        if (ok) {
          prev.request = step;
          prev.x = trim_state(ac, step, cur.z);
          double act[5];
          unpack(ac, step, cur.z, prev.alpha, prev.beta, prev.phi, prev.theta, act);
        }
      }
      if (ok) best = cur;
    }
  }
  return finish(ac, req, best, opt);
}

std::vector<TrimResult> solve_trim_grid(const Aircraft& ac, double airspeed,
                                        const std::vector<double>& kappas,
                                        const std::vector<double>& gammas, const TrimOptions& opt) {
  std::vector<TrimResult> out;
  out.reserve(kappas.size() * gammas.size());
  for (std::size_t i = 0; i < kappas.size(); ++i) {
    for (std::size_t j = 0; j < gammas.size(); ++j) {
      TrimRequest r;
      r.airspeed = airspeed;
      r.kappa = kappas[i];
      r.gamma = gammas[j];
      // continue from the neighbour along gamma, else along kappa
      const TrimResult* seed = nullptr;
      if (j > 0)
        seed = &out.back();
      else if (i > 0)
        seed = &out[out.size() - gammas.size()];
      out.push_back(solve_trim(ac, r, opt, seed));
    }
  }
  return out;
}

std::string trim_table(const Aircraft& ac, const std::vector<TrimResult>& trims) {
  const AircraftParams& p = ac.p;
  std::string out =
      "| kappa [1/m] | gamma [rad] | alpha [rad] | phi [rad] | theta [rad] | dE [rad] | dA [rad] | "
      "dR [rad] | n [rev/s] | n/n_max | T [N] | chi-psi [deg] | max util | max resid |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char buf[512];
  for (const TrimResult& t : trims) {
    const StateVector& x = t.x;
    const double util = std::max({std::abs(x[kDE]) / p.dE_max, std::abs(x[kDAl]) / p.dA_max,
                                  std::abs(x[kDAr]) / p.dA_max, std::abs(x[kDR]) / p.dR_max});
    // "-0" would print for tiny negative values; the report prints 0
    auto z = [](double v) { return v == 0.0 ? 0.0 : v; };
    std::snprintf(buf, sizeof buf,
                  "| %g | %g | %.5f | %+.5f | %+.5f | %+.5f | %+.5f | %+.5f | %.3f | %.3f | %+.3f "
                  "| %+.3f | %.0f%% | %.0e |\n",
                  z(t.request.kappa), z(t.request.gamma), t.alpha, t.phi, t.theta, x[kDE],
                  0.5 * (x[kDAl] + x[kDAr]), x[kDR], x[kN], x[kN] / p.n_max, t.thrust,
                  t.chi_minus_psi * kRadToDeg, 100.0 * util, t.residual);
    out += buf;
  }
  return out;
}

}  // namespace hyperrl::sim
