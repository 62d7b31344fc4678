// The classical autopilot's design (docs/autopilot.md): the linearisation at a trim and the gains
// placed on each loop's reduced model.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include "autopilot_models.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/autopilot.h"

namespace hyperrl::env {

namespace autopilot_detail {

/// Central difference step for a value of size x.
double step_of(double x) { return 1e-6 * std::max(1.0, std::abs(x)); }

Eigen::RowVectorXd unit(int n, int i) {
  Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(n);
  r(i) = 1.0;
  return r;
}

/// The poles of s² + 2ζω s + ω² as place() takes them: the upper one of a complex pair (ζ < 1),
/// or the two real ones (ζ ≥ 1; a double root is split by ±1 % of ω so that both are imposed).
std::vector<std::complex<double>> pole(double w, double z) {
  if (z < 1) return {{-z * w, w * std::sqrt(1 - z * z)}};
  const double r = std::max(std::sqrt(z * z - 1), 0.01);
  return {{-w * (z - r), 0.0}, {-w * (z + r), 0.0}};
}

std::vector<std::complex<double>> operator+(std::vector<std::complex<double>> a,
                                            const std::vector<std::complex<double>>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// Gains g of u = −Σ g_i (M_i x) that put the closed loop A − B Σ g_i M_i's poles at `poles` (a
/// complex pole stands for its pair: two equations; a real one for one): det(pI − A + B K) =
/// det(pI − A) (1 + K (pI − A)⁻¹ B), so each pole asks K (pI − A)⁻¹ B = −1, linear in g.
Eigen::VectorXd place(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                      const std::vector<Eigen::RowVectorXd>& M,
                      const std::vector<std::complex<double>>& poles) {
  using C = std::complex<double>;
  const int n = static_cast<int>(A.rows()), k = static_cast<int>(M.size());
  Eigen::MatrixXd E(k, k);
  Eigen::VectorXd rhs(k);
  int row = 0;
  for (const C& p : poles) {
    const Eigen::MatrixXcd S = p * Eigen::MatrixXcd::Identity(n, n) - A.cast<C>();
    const Eigen::VectorXcd G = S.partialPivLu().solve(B.cast<C>());
    Eigen::VectorXcd c(k);
    for (int i = 0; i < k; ++i) c(i) = (M[static_cast<std::size_t>(i)].cast<C>() * G)(0);
    E.row(row) = c.real().transpose();
    rhs(row++) = -1.0;
    if (p.imag() != 0.0) {
      E.row(row) = c.imag().transpose();
      rhs(row++) = 0.0;
    }
  }
  if (row != k) throw Error("autopilot: pole placement with a mismatched count of poles and gains");
  return E.fullPivLu().solve(rhs);
}

/// The longitudinal rows and columns (w, q, θ) of the Jacobian, input δE (the actuator state).
DesignModel pitch_model(const Linearization& L) {
  const int idx[3] = {sim::kW, sim::kQ, sim::kTheta};
  DesignModel m{Eigen::MatrixXd(3, 3), Eigen::VectorXd(3)};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.A(i, j) = L.A[idx[i]][idx[j]];
    m.B(i) = L.A[idx[i]][sim::kDE];
  }
  return m;
}

/// The pitch loop closed on (w, q, θ); the step input is θ_c (B k_pθ).
DesignModel pitch_closed(const Linearization& L, const AutopilotGains& g) {
  DesignModel m = pitch_model(L);
  const Eigen::RowVector3d K(0, g.kd_theta, g.kp_theta);
  m.A -= m.B * K;
  m.B *= g.kp_theta;
  return m;
}

/// y / u at steady state of ẋ = A x + B u, y = C x: −C A⁻¹ B.
double dc_gain(const DesignModel& m, const Eigen::RowVectorXd& C) {
  return -(C * m.A.partialPivLu().solve(m.B))(0);
}

/// (w, q, θ, h, ∫h) with the pitch loop closed; input θ_c.
DesignModel altitude_model(const Linearization& L, const AutopilotGains& g) {
  const DesignModel p = pitch_closed(L, g);
  DesignModel m{Eigen::MatrixXd::Zero(5, 5), Eigen::VectorXd::Zero(5)};
  m.A.topLeftCorner(3, 3) = p.A;
  m.B.head(3) = p.B;
  const int idx[3] = {sim::kW, sim::kQ, sim::kTheta};
  for (int j = 0; j < 3; ++j) m.A(3, j) = -L.A[sim::kPd][idx[j]];  // ḣ = −ṗ_d
  m.A(4, 3) = 1.0;                                                 // the integrator of e_h
  return m;
}

/// (v, p, r, φ, ∫β) with the roll loop closed (course open); input δR (the actuator state).
DesignModel rudder_model(const Linearization& L, const AutopilotGains& g) {
  const int idx[4] = {sim::kV, sim::kP, sim::kR, sim::kPhi};
  DesignModel m{Eigen::MatrixXd::Zero(5, 5), Eigen::VectorXd::Zero(5)};
  Eigen::VectorXd bA(4);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) m.A(i, j) = L.A[idx[i]][idx[j]];
    m.B(i) = L.A[idx[i]][sim::kDR];
    bA(i) = L.A[idx[i]][sim::kDAl] + L.A[idx[i]][sim::kDAr];
  }
  // δA = −k_pφ φ − k_dφ p
  for (int i = 0; i < 4; ++i) {
    m.A(i, 3) -= bA(i) * g.kp_phi;
    m.A(i, 1) -= bA(i) * g.kd_phi;
  }
  m.A(4, 0) = 1.0 / L.V;  // ∫β
  return m;
}

/// (v, p, r, φ, ψ, ∫β, ∫χ) with the roll and rudder loops closed; input φ_c (through the roll
/// loop). The course is χ = ψ + v / V (no wind).
DesignModel course_model(const Linearization& L, const AutopilotGains& g) {
  const int idx[5] = {sim::kV, sim::kP, sim::kR, sim::kPhi, sim::kPsi};
  DesignModel m{Eigen::MatrixXd::Zero(7, 7), Eigen::VectorXd::Zero(7)};
  Eigen::VectorXd bA(5), bR(5);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) m.A(i, j) = L.A[idx[i]][idx[j]];
    bA(i) = L.A[idx[i]][sim::kDAl] + L.A[idx[i]][sim::kDAr];
    bR(i) = L.A[idx[i]][sim::kDR];
  }
  for (int i = 0; i < 5; ++i) {
    // δA = k_pφ (φ_c − φ) − k_dφ p; δR = −k_β v / V − k_r r − k_iβ ∫β
    m.A(i, 3) -= bA(i) * g.kp_phi;
    m.A(i, 1) -= bA(i) * g.kd_phi;
    m.A(i, 0) -= bR(i) * g.k_beta / L.V;
    m.A(i, 2) -= bR(i) * g.k_r;
    m.A(i, 5) -= bR(i) * g.ki_beta;
    m.B(i) = bA(i) * g.kp_phi;
  }
  m.A(5, 0) = 1.0 / L.V;  // ∫β
  m.A(6, 0) = 1.0 / L.V;  // ∫χ, χ = ψ + v / V
  m.A(6, 4) = 1.0;
  return m;
}

/// course_model with the cross-track error e_y (ė_y = V χ about a north-bound path) in place of
/// ∫χ: the L1 loop's design model (input φ_c).
DesignModel cross_track_model(const Linearization& L, const AutopilotGains& g) {
  DesignModel m = course_model(L, g);
  m.A.row(6).setZero();
  m.A(6, 0) = 1.0;  // V (v / V)
  m.A(6, 4) = L.V;  // V ψ
  return m;
}

/// The linear L1 law φ_c = −(2 V² / (g L1)) (χ + e_y / L1) on cross_track_model's state.
Eigen::RowVectorXd l1_row(const Linearization& L, const AutopilotDesign& d) {
  Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(7);
  const double k = 2 * L.V * L.V / (9.80665 * d.l1_m);
  r(0) = k / L.V;
  r(4) = k;
  r(6) = k / d.l1_m;
  return r;
}

/// The step of y = C x for ẋ = A x + B (a unit step), sampled every dt (RK4, 40 pieces a step).
std::vector<double> model_step(const DesignModel& m, const Eigen::RowVectorXd& C, double dt,
                               std::size_t n) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.A.rows());
  std::vector<double> y(n, 0.0);
  const int sub = 40;
  const double h = dt / sub;
  const auto f = [&](const Eigen::VectorXd& s) { return Eigen::VectorXd(m.A * s + m.B); };
  for (std::size_t k = 0; k < n; ++k) {
    y[k] = (C * x)(0);
    for (int i = 0; i < sub; ++i) {
      const Eigen::VectorXd k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                            k4 = f(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  return y;
}
}  // namespace autopilot_detail

using namespace autopilot_detail;

Linearization linearize(const sim::Aircraft& ac, const sim::TrimResult& trim) {
  Linearization L;
  L.trim = trim;
  L.V = trim.request.airspeed;
  const sim::StepInputs in{};
  const sim::StateVector x0 = trim.x;
  const sim::Command u0 = trim.cmd;
  // one central difference per state (A's columns) and per command (B's)
  for (int j = 0; j < sim::kStateSize + sim::kNumCommands; ++j) {
    const bool state = j < sim::kStateSize;
    sim::StateVector xp = x0, xm = x0;
    sim::Command up = u0, um = u0;
    double& p = state ? xp[j] : up[j - sim::kStateSize];
    double& m = state ? xm[j] : um[j - sim::kStateSize];
    const double h = step_of(p);
    p += h;
    m -= h;
    const sim::StateVector fp = sim::derivatives(ac, xp, up, in),
                           fm = sim::derivatives(ac, xm, um, in);
    for (int i = 0; i < sim::kStateSize; ++i)
      (state ? L.A[i][j] : L.B[i][j - sim::kStateSize]) = (fp[i] - fm[i]) / (2 * h);
  }
  const auto& A = L.A;
  const double V = L.V;
  // roll rate through both aileron states (one command drives both)
  L.a_phi1 = -A[sim::kP][sim::kP];
  L.a_phi2 = A[sim::kP][sim::kDAl] + A[sim::kP][sim::kDAr];
  // pitch: q̇ = M_q q + M_w w + M_δE δE with α ≈ w / V ≈ θ
  L.a_theta1 = -A[sim::kQ][sim::kQ];
  L.a_theta2 = -A[sim::kQ][sim::kW] * V;
  L.a_theta3 = A[sim::kQ][sim::kDE];
  // airspeed ≈ u
  L.a_V1 = -A[sim::kU][sim::kU];
  L.a_V2 = A[sim::kU][sim::kN];
  {
    sim::StateVector xp = x0, xm = x0;
    const double h = step_of(x0[sim::kV]);
    xp[sim::kV] += h;
    xm[sim::kV] -= h;
    const sim::Vec3 fp = sim::specific_force(ac, xp, {}, {}),
                    fm = sim::specific_force(ac, xm, {}, {});
    L.fy_beta = (fp[1] - fm[1]) / (2 * h) * V;
  }
  return L;
}

AutopilotGains design_gains(const Linearization& L, const AutopilotDesign& d) {
  AutopilotGains g;
  if (L.a_phi2 == 0 || L.a_theta3 == 0 || L.a_V2 == 0 || L.fy_beta == 0)
    throw Error("autopilot: the linearisation has no control authority (a zero input gain)");
  // roll (Beard & McLain §6.3.1): ω_φ² = a_φ2 k_pφ, 2 ζ_φ ω_φ = a_φ1 + a_φ2 k_dφ
  // (where the airframe's own roll damping a_φ1 exceeds 2 ζ_φ ω_φ the rate term would have to
  // undamp it, a right-half-plane zero: k_dφ = 0 then, and the loop is better damped than asked)
  g.kp_phi = d.roll_wn * d.roll_wn / L.a_phi2;
  g.kd_phi = std::max(0.0, (2 * d.roll_zeta * d.roll_wn - L.a_phi1) / L.a_phi2) *
             (L.a_phi2 > 0 ? 1.0 : -1.0);
  // pitch, on the short-period model (w, q, θ) the Jacobian gives (the textbook's α ≈ θ drops
  // the path: here θ settles where the aircraft climbs): δE = k_pθ (θ_c − θ) − k_dθ q; k_dθ
  // damps the short period to ζ_sp at its own frequency √a_θ2 (Beard & McLain §6.4.1's k_dθ),
  // k_pθ puts the attitude's real pole at −ω_θ (its bandwidth)
  {
    if (L.a_theta2 <= 0)
      throw Error("autopilot: the airframe has no pitch stiffness (a_theta2 <= 0)");
    g.kd_theta = (2 * d.short_period_zeta * std::sqrt(L.a_theta2) - L.a_theta1) / L.a_theta3;
    const DesignModel m = pitch_model(L);
    const std::complex<double> p(-d.pitch_wn, 0.0);
    const Eigen::MatrixXcd S =
        p * Eigen::MatrixXcd::Identity(3, 3) - m.A.cast<std::complex<double>>();
    const Eigen::VectorXcd G = S.partialPivLu().solve(m.B.cast<std::complex<double>>());
    g.kp_theta = (-1.0 - g.kd_theta * G(1).real()) / G(2).real();
    g.K_theta_dc = dc_gain(pitch_closed(L, g), unit(3, 2));
  }
  // altitude from pitch, on (w, q, θ, h, ∫h) with the pitch loop closed: θ_c = −k_ph e_h − k_ih
  // ∫e_h
  {
    const DesignModel m = altitude_model(L, g);
    const Eigen::Vector2d k =
        place(m.A, m.B, {unit(5, 3), unit(5, 4)}, pole(d.altitude_wn, d.altitude_zeta));
    g.kp_h = k(0);
    g.ki_h = k(1);
  }
  // airspeed from the propeller speed (§6.4.3)
  g.kp_V = (2 * d.airspeed_zeta * d.airspeed_wn - L.a_V1) / L.a_V2;
  g.ki_V = d.airspeed_wn * d.airspeed_wn / L.a_V2;
  // rudder, on (v, p, r, φ, ∫β) with the roll loop closed: δR = −k_β β̂ − k_r Δr − k_iβ ∫β̂, the
  // Dutch roll placed at (ω, ζ) and the integrator's pole at −p
  {
    const DesignModel m = rudder_model(L, g);
    Eigen::RowVectorXd mb = Eigen::RowVectorXd::Zero(5);
    mb(0) = 1.0 / L.V;
    const Eigen::Vector3d k =
        place(m.A, m.B, {mb, unit(5, 2), unit(5, 4)},
              pole(d.dutch_roll_wn, d.dutch_roll_zeta) +
                  std::vector<std::complex<double>>{{-d.sideslip_integrator, 0.0}});
    g.k_beta = k(0);
    g.k_r = k(1);
    g.ki_beta = k(2);
  }
  for (double v : {g.kp_theta, g.kd_theta, g.kp_h, g.ki_h, g.k_beta, g.k_r, g.ki_beta})
    if (!std::isfinite(v)) throw Error("autopilot: the pole placement has no solution");
  return g;
}

}  // namespace hyperrl::env
