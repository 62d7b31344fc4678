// The model equations of docs/model.md §1 Airframe and equations of motion, written once as inline
// templates over a maths policy so that the scalar API (std:: maths) and the vectorised batch
// kernel (libmvec through simd-declared aliases) run the same operations in the same order as the
// Python reference. Private to src/sim.
#pragma once

#include <cmath>

#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/rotation.h"

#define HYPERRL_SIM_INLINE inline __attribute__((always_inline))

namespace hyperrl::sim::detail {

/// Scalar glibc maths (GCC may fuse sin/cos into sincos here; that is fine for scalar code).
struct ScalarMath {
  static HYPERRL_SIM_INLINE void sincos(double x, double& s, double& c) {
    s = std::sin(x);
    c = std::cos(x);
  }
  /// e1 = exp(−M (α − α0)) and e2 = exp(M (α + α0)) of the stall blend
  static HYPERRL_SIM_INLINE void blend_exps(const Aircraft& ac, double alpha, double& e1,
                                            double& e2) {
    const double M = ac.p.M_blend, a0 = ac.p.alpha0;
    e1 = std::exp(-M * (alpha - a0));
    e2 = std::exp(M * (alpha + a0));
  }
  /// sin and cos of alpha = atan2(y, x)
  static HYPERRL_SIM_INLINE void sincos_of_atan2(double /*y*/, double /*x*/, double alpha,
                                                 double& s, double& c) {
    s = std::sin(alpha);
    c = std::cos(alpha);
  }
  static HYPERRL_SIM_INLINE double atan2(double y, double x) { return std::atan2(y, x); }
  static HYPERRL_SIM_INLINE double asin(double x) { return std::asin(x); }
  static HYPERRL_SIM_INLINE double sqrt(double x) { return std::sqrt(x); }
};

/// Air data and coefficient bookkeeping of one force evaluation (dead code in the batch kernel
/// unless read).
struct Aux {
  double Va, alpha, beta, qbar, T, Q, Jinv, sigma;
  double C[6];  // aero coefficients incl. Δ_C, excl. propeller
};

/// The static lift coefficient C_L(α) of B&M eq. 4.9: the linear curve blended into flat-plate lift
/// by the sigmoid σ(α) (written to `sigma`); sa, ca = sin α, cos α.
template <class M>
HYPERRL_SIM_INLINE double blended_lift(const Aircraft& ac, double alpha, double sa, double ca,
                                       double& sigma) {
  const AircraftParams& P = ac.p;
  double e1, e2;
  M::blend_exps(ac, alpha, e1, e2);
  sigma = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
  const double CL_lin = P.CL_0 + P.CL_alpha * alpha;
  return (1.0 - sigma) * CL_lin + sigma * (2.0 * std::copysign(1.0, alpha) * sa * sa * ca);
}

/// Forces (gravity excluded) and moments, body axes (docs/model.md §1). X: 17-state (actuator
/// outputs in X[12..16]); wind: NED; dC: Δ_C; R: R_Ib of X's Euler angles.
template <class M>
HYPERRL_SIM_INLINE void forces_moments(const Aircraft& ac, const double* X, const double* wind,
                                       const double* dC, const double* R, double* F, double* Mo,
                                       Aux& aux) {
  const AircraftParams& P = ac.p;
  const double u = X[3], v = X[4], w = X[5];
  const double p = X[9], q = X[10], r = X[11];
  const double dE = X[12], dAl = X[13], dAr = X[14], dR = X[15], n = X[16];
  // air-relative velocity v_r = v - R_Ib^T v_w
  const double ur = u - (R[0] * wind[0] + R[3] * wind[1] + R[6] * wind[2]);
  const double vr = v - (R[1] * wind[0] + R[4] * wind[1] + R[7] * wind[2]);
  const double wr = w - (R[2] * wind[0] + R[5] * wind[1] + R[8] * wind[2]);
  const double Va = M::sqrt(ur * ur + vr * vr + wr * wr);
  const double alpha = M::atan2(wr, ur);
  const double beta = M::asin(vr / Va);
  const double qbar = 0.5 * P.rho * Va * Va;
  const double b = P.b, c = P.c, S = P.S;
  const double ph = p * b / (2.0 * Va);
  const double qh = q * c / (2.0 * Va);
  const double rh = r * b / (2.0 * Va);
  const double dA = 0.5 * (dAl + dAr);  // effective aileron
  const double dAd = dAr - dAl;         // differential aileron
  // longitudinal, stability axes (B&M eqs. 4.9-4.11) with the sigmoid stall blend
  const double CL_lin = P.CL_0 + P.CL_alpha * alpha;
  double sa, ca;
  M::sincos_of_atan2(wr, ur, alpha, sa, ca);
  double sigma;
  const double CL_a = blended_lift<M>(ac, alpha, sa, ca, sigma);
  const double CD_a = P.CD_p + CL_lin * CL_lin / (M_PI * P.e_oswald * ac.AR);
  const double CLift = CL_a + P.CL_q * qh + P.CL_dE * dE;
  const double CDrag =
      CD_a + P.CD_q * qh + P.CD_dE * dE + P.CD_beta2 * beta * beta + P.CD_dR2 * dR * dR;
  double CX = -CDrag * ca + CLift * sa;
  double CZ = -CDrag * sa - CLift * ca;
  double CY = P.CY_0 + P.CY_beta * beta + P.CY_p * ph + P.CY_r * rh + P.CY_dA * dA + P.CY_dR * dR;
  double Cl = P.Cl_0 + P.Cl_beta * beta + P.Cl_p * ph + P.Cl_r * rh + P.Cl_dA * dA + P.Cl_dR * dR;
  double Cm = P.Cm_0 + P.Cm_alpha * alpha + P.Cm_q * qh + P.Cm_dE * dE + P.Cm_dA_diff * dAd +
              P.Cm_dR2 * dR * dR;
  double Cn = P.Cn_0 + P.Cn_beta * beta + P.Cn_p * ph + P.Cn_r * rh + P.Cn_dA * dA + P.Cn_dR * dR;
  // additive perturbations Δ_C = [ΔC_X, ΔC_Y, ΔC_Z, ΔC_l, ΔC_m, ΔC_n]
  CX += dC[0];
  CY += dC[1];
  CZ += dC[2];
  Cl += dC[3];
  Cm += dC[4];
  Cn += dC[5];
  // propeller in the division-free dimensional form (safe at n -> 0 and V -> 0)
  const double Dp = P.D_prop;
  const double nD = n * Dp;
  const double T_fit = P.rho * Dp * Dp * (P.C_T0 * nD * nD + P.C_T1 * nD * Va + P.C_T2 * Va * Va);
  // braking floor of a windmilling/stopped propeller (docs/model.md §1): the fit is not trusted
  // below n_valid_min, where its quadratic gives far more drag than a stopped propeller
  const double T_floor = -qbar * P.brake_CDA;
  const double T = ac.thrust_floor && T_fit < T_floor ? T_floor : T_fit;
  const double Q = P.rho * Dp * Dp * Dp * (P.C_Q0 * nD * nD + P.C_Q1 * nD * Va + P.C_Q2 * Va * Va);
  const double ce = ac.cos_eps_T, se = ac.sin_eps_T;
  // total force and moment; thrust acts at [x_p, 0, 0] along [cos eps, sin eps, 0]
  const double qS = qbar * S;
  F[0] = qS * CX + T * ce;
  F[1] = qS * CY + T * se;
  F[2] = qS * CZ;
  Mo[0] = qS * b * Cl - P.spin * Q;
  Mo[1] = qS * c * Cm;
  Mo[2] = qS * b * Cn + P.x_p * T * se;
  aux.Va = Va;
  aux.alpha = alpha;
  aux.beta = beta;
  aux.qbar = qbar;
  aux.T = T;
  aux.Q = Q;
  aux.Jinv = nD / Va;
  aux.sigma = sigma;
  aux.C[0] = CX;
  aux.C[1] = CY;
  aux.C[2] = CZ;
  aux.C[3] = Cl;
  aux.C[4] = Cm;
  aux.C[5] = Cn;
}

/// The 17-state derivative (docs/model.md §1, actuator lags §2). cmdc: the command ALREADY clipped
/// to the limits; keep[a] = 0 for a stuck actuator a (its derivative becomes 0), 1 otherwise.
template <class M>
HYPERRL_SIM_INLINE void derivs(const Aircraft& ac, const double* X, const double* cmdc,
                               const double* wind, const double* dC, const double* keep, double* Xd,
                               Aux& aux) {
  const AircraftParams& P = ac.p;
  const double u = X[3], v = X[4], w = X[5];
  const double phi = X[6], th = X[7], psi = X[8];
  const double p = X[9], q = X[10], r = X[11];
  double cf, sf, ct, st, cp, sp;
  M::sincos(phi, sf, cf);
  M::sincos(th, st, ct);
  M::sincos(psi, sp, cp);
  double R[9];
  rot_ned_from_body(cf, sf, ct, st, cp, sp, R);
  double F[3], Mo[3];
  forces_moments<M>(ac, X, wind, dC, R, F, Mo, aux);
  const double m = P.mass, g = P.g;
  // kinematics and rigid body (B&M Γ form)
  ned_from_body(R, X + 3, Xd);  // ṗ = R_Ib [u v w]
  Xd[3] = r * v - q * w - g * st + F[0] / m;
  Xd[4] = p * w - r * u + g * ct * sf + F[1] / m;
  Xd[5] = q * u - p * v + g * ct * cf + F[2] / m;
  Xd[6] = p + (q * sf + r * cf) * st / ct;
  Xd[7] = q * cf - r * sf;
  Xd[8] = (q * sf + r * cf) / ct;
  Xd[9] = ac.G1 * p * q - ac.G2 * q * r + ac.G3 * Mo[0] + ac.G4 * Mo[2];
  Xd[10] = ac.G5 * p * r - ac.G6 * (p * p - r * r) + Mo[1] / P.Jyy;
  Xd[11] = ac.G7 * p * q - ac.G1 * q * r + ac.G4 * Mo[0] + ac.G8 * Mo[2];
  // first-order actuators on the clipped command; stuck actuators do not move
  const double ts = P.tau_surface, tn = P.tau_n;
  Xd[12] = (cmdc[0] - X[12]) / ts * keep[0];
  Xd[13] = (cmdc[1] - X[13]) / ts * keep[1];
  Xd[14] = (cmdc[1] - X[14]) / ts * keep[2];
  Xd[15] = (cmdc[2] - X[15]) / ts * keep[3];
  Xd[16] = (cmdc[3] - X[16]) / tn * keep[4];
}

/// One RK4 piece of length h over the 17-vector, in place. The weighted sum k1 + 2k2 + 2k3 + k4
/// is accumulated left to right as each stage ends (the same rounding as the one-line sum) so
/// that fewer stage vectors stay live.
template <class M>
HYPERRL_SIM_INLINE void rk4(const Aircraft& ac, double* X, const double* cmdc, const double* wind,
                            const double* dC, const double* keep, double h) {
  constexpr int n = 17;
  double k[n], sum[n], Y[n];
  Aux aux;
  const double hh = 0.5 * h;
  derivs<M>(ac, X, cmdc, wind, dC, keep, k, aux);
#pragma GCC unroll 17
  for (int i = 0; i < n; ++i) {
    sum[i] = k[i];
    Y[i] = X[i] + hh * k[i];
  }
  derivs<M>(ac, Y, cmdc, wind, dC, keep, k, aux);
#pragma GCC unroll 17
  for (int i = 0; i < n; ++i) {
    sum[i] = sum[i] + 2.0 * k[i];
    Y[i] = X[i] + hh * k[i];
  }
  derivs<M>(ac, Y, cmdc, wind, dC, keep, k, aux);
#pragma GCC unroll 17
  for (int i = 0; i < n; ++i) {
    sum[i] = sum[i] + 2.0 * k[i];
    Y[i] = X[i] + h * k[i];
  }
  derivs<M>(ac, Y, cmdc, wind, dC, keep, k, aux);
  const double h6 = h / 6.0;
#pragma GCC unroll 17
  for (int i = 0; i < n; ++i) X[i] = X[i] + h6 * (sum[i] + k[i]);
}

/// Clipping as in docs/model.md §2 (lo if v < lo, hi if v > hi, else v); NaN passes through.
HYPERRL_SIM_INLINE double sat(double v, double lo, double hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace hyperrl::sim::detail
