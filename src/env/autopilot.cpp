// The classical autopilot (docs/autopilot.md): linearisation, gain design and the control law.
#include "hyperrl/env/autopilot.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include "hyperrl/core/error.h"

namespace hyperrl::env {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.80665;

double clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

/// Central difference step for a value of size x.
double step_of(double x) { return 1e-6 * std::max(1.0, std::abs(x)); }

/// A reduced single-input linear model ẋ = A x + B u (the design model of one loop).
struct DesignModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
};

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
}  // namespace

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

namespace hyperrl::env {

const char* to_string(ApLoop loop) {
  switch (loop) {
    case ApLoop::kRoll:
      return "roll";
    case ApLoop::kCrossTrack:
      return "cross-track (L1)";
    case ApLoop::kPitch:
      return "pitch";
    case ApLoop::kAltitude:
      return "altitude";
    case ApLoop::kAirspeed:
      return "airspeed";
    case ApLoop::kSideslip:
      return "sideslip";
  }
  return "?";
}

double StepResponse::max_error(const std::vector<double>& other) const {
  double m = 0;
  for (std::size_t k = 0; k < y.size() && k < other.size(); ++k)
    m = std::max(m, std::abs(y[k] - other[k]));
  return m / std::abs(amplitude);
}

namespace {

/// The inputs of the law from a true state about north-bound straight-and-level trim (no noise):
/// what the observation would carry with the reference at the trim and on the north axis.
ApInputs inputs_from_state(const sim::Aircraft& ac, const Linearization& L,
                           const sim::StateVector& X) {
  const sim::StateVector& x0 = L.trim.x;
  ApInputs in;
  in.e_p = X[sim::kP] - x0[sim::kP];
  in.e_q = X[sim::kQ] - x0[sim::kQ];
  in.e_r = X[sim::kR] - x0[sim::kR];
  in.e_V =
      std::sqrt(X[sim::kU] * X[sim::kU] + X[sim::kV] * X[sim::kV] + X[sim::kW] * X[sim::kW]) - L.V;
  in.e_phi = X[sim::kPhi] - x0[sim::kPhi];
  in.e_theta = X[sim::kTheta] - x0[sim::kTheta];
  in.e_h = -(X[sim::kPd] - x0[sim::kPd]);
  const sim::Vec3 v = sim::velocity_ned(X);
  in.e_chi = std::atan2(v[1], v[0]) - L.trim.chi_minus_psi;
  in.e_y = X[sim::kPe] - x0[sim::kPe];
  const sim::Vec3 f = sim::specific_force(ac, X, {}, {});
  in.e_fy = f[1] - L.trim.specific_force[1];
  in.e_fz = f[2] - L.trim.specific_force[2];
  for (std::size_t j = 0; j < 4; ++j) in.ref[j] = L.trim.cmd[j];
  return in;
}

/// One loop's design model for the checks: its reduced model with the loop's own feedback open,
/// that feedback u = −K x, how a unit command step enters the closed loop (ẋ = (A − B K) x +
/// Bref), the regulated output, and the actuator lag in front of the loop (0: none).
struct LoopModel {
  DesignModel open;
  Eigen::RowVectorXd K, C;
  Eigen::VectorXd Bref;
  double tau = 0;
};

LoopModel loop_model(const Autopilot& ap, ApLoop loop) {
  const Linearization& L = ap.linearization();
  const AutopilotGains& g = ap.gains();
  const sim::AircraftParams& p = ap.aircraft().p;
  LoopModel m;
  const auto two = [](double a00, double a01, double a10, double a11, double b0, double b1) {
    DesignModel d{Eigen::MatrixXd(2, 2), Eigen::VectorXd(2)};
    d.A << a00, a01, a10, a11;
    d.B << b0, b1;
    return d;
  };
  switch (loop) {
    case ApLoop::kRoll:  // (φ, p): ṗ = −a_φ1 p + a_φ2 δA, δA = k_pφ (φ_c − φ) − k_dφ p
      m.open = two(0, 1, 0, -L.a_phi1, 0, L.a_phi2);
      m.K = g.kp_phi * unit(2, 0) + g.kd_phi * unit(2, 1);
      m.Bref = m.open.B * g.kp_phi;
      m.C = unit(2, 0);
      m.tau = p.tau_surface;
      break;
    case ApLoop::kAirspeed:  // (V, ∫V): V̇ = −a_V1 V + a_V2 n, n = −k_pV ΔV − k_iV ∫ΔV
      m.open = two(-L.a_V1, 0, 1, 0, L.a_V2, 0);
      m.K = g.kp_V * unit(2, 0) + g.ki_V * unit(2, 1);
      m.Bref = m.open.B * g.kp_V - unit(2, 1).transpose();
      m.C = unit(2, 0);
      m.tau = p.tau_n;
      break;
    case ApLoop::kPitch:
      m.open = pitch_model(L);
      m.K = g.kd_theta * unit(3, 1) + g.kp_theta * unit(3, 2);
      m.Bref = m.open.B * g.kp_theta;
      m.C = unit(3, 2);
      m.tau = p.tau_surface;
      break;
    case ApLoop::kAltitude:  // the pitch loop inside, closed
      m.open = altitude_model(L, g);
      m.K = g.kp_h * unit(5, 3) + g.ki_h * unit(5, 4);
      m.Bref = m.open.B * g.kp_h - unit(5, 4).transpose();
      m.C = unit(5, 3);
      break;
    case ApLoop::kSideslip:
      m.open = rudder_model(L, g);
      m.C = unit(5, 0) / L.V;  // β = v / V
      m.K = g.k_beta * m.C + g.k_r * unit(5, 2) + g.ki_beta * unit(5, 4);
      m.Bref = m.open.B * g.k_beta - unit(5, 4).transpose();
      m.tau = p.tau_surface;
      break;
    case ApLoop::kCrossTrack:  // the roll and rudder loops inside, closed
      m.open = cross_track_model(L, g);
      m.K = l1_row(L, ap.design());
      m.Bref = m.open.B * m.K(6);  // e_y − e_y,c: the command enters through the e_y term
      m.C = unit(7, 6);
      break;
  }
  return m;
}

/// A − B K of a loop model.
Eigen::MatrixXd closed(const LoopModel& m) { return m.open.A - m.open.B * m.K; }

}  // namespace

StepResponse step_response(Autopilot& ap, ApLoop loop, double amplitude, double seconds,
                           bool linear) {
  const Linearization& L = ap.linearization();
  const double dt = ap.dt();
  const auto n = static_cast<std::size_t>(std::llround(seconds / dt)) + 1;
  StepResponse r;
  r.amplitude = amplitude;
  // the aircraft the autopilot was built for, through its linearisation's trim
  const sim::Aircraft& ac = ap.aircraft();
  const sim::StateVector x0 = L.trim.x;
  sim::StateVector X = x0;
  ApState st;
  const auto lin_step = [&](const sim::StateVector& Xs, const sim::Command& u) {
    // RK4 on ẋ = A δx + B δu
    std::array<double, sim::kStateSize> dx{};
    for (int i = 0; i < sim::kStateSize; ++i) dx[i] = Xs[i] - x0[i];
    std::array<double, 4> du{};
    for (std::size_t j = 0; j < 4; ++j) du[j] = u[j] - L.trim.cmd[j];
    const auto f = [&](const std::array<double, sim::kStateSize>& s) {
      std::array<double, sim::kStateSize> o{};
      for (int i = 0; i < sim::kStateSize; ++i) {
        double a = 0;
        for (int j = 0; j < sim::kStateSize; ++j) a += L.A[i][j] * s[j];
        for (int j = 0; j < 4; ++j) a += L.B[i][j] * du[static_cast<std::size_t>(j)];
        o[i] = a;
      }
      return o;
    };
    const auto add = [](std::array<double, sim::kStateSize> a,
                        const std::array<double, sim::kStateSize>& b, double c) {
      for (int i = 0; i < sim::kStateSize; ++i) a[i] += c * b[i];
      return a;
    };
    const auto k1 = f(dx), k2 = f(add(dx, k1, dt / 2)), k3 = f(add(dx, k2, dt / 2)),
               k4 = f(add(dx, k3, dt));
    sim::StateVector out;
    for (int i = 0; i < sim::kStateSize; ++i)
      out[i] = x0[i] + dx[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return out;
  };
  for (std::size_t k = 0; k < n; ++k) {
    ApInputs in = inputs_from_state(ac, L, X);
    double y = 0;
    switch (loop) {  // the step enters as the loop's command; its outer loop is held open
      case ApLoop::kRoll:
        y = in.e_phi;
        in.e_phi -= amplitude;
        in.e_chi = in.e_y = 0;
        break;
      case ApLoop::kCrossTrack:
        y = in.e_y;
        in.e_y -= amplitude;
        break;
      case ApLoop::kPitch:
        y = in.e_theta;
        in.e_theta -= amplitude;
        in.e_h = 0;
        st.i_h = 0;
        break;
      case ApLoop::kAltitude:
        y = in.e_h;
        in.e_h -= amplitude;
        break;
      case ApLoop::kAirspeed:
        y = in.e_V;
        in.e_V -= amplitude;
        break;
      case ApLoop::kSideslip:
        y = in.e_fy / L.fy_beta;
        in.e_fy -= amplitude * L.fy_beta;
        break;
    }
    r.t.push_back(static_cast<double>(k) * dt);
    r.y.push_back(y);
    const std::array<double, 4> off = ap.law(in, nullptr, st);
    sim::Command u;
    for (std::size_t j = 0; j < 4; ++j) u[j] = L.trim.cmd[j] + off[j];
    X = linear ? lin_step(X, u) : sim::rk4_step(ac, X, u, sim::StepInputs{}, dt);
  }
  // the design's response
  const LoopModel lm = loop_model(ap, loop);
  r.y_design = model_step(DesignModel{closed(lm), lm.Bref}, lm.C, dt, n);
  for (double& v : r.y_design) v *= amplitude;
  return r;
}

LoopMargins loop_margins(const Autopilot& ap, ApLoop loop) {
  using C = std::complex<double>;
  const double delay = 1.5 * ap.dt();
  // K (sI − A)⁻¹ B of the loop's design model, broken at its input, with its actuator lag and
  // the computer's delay
  const LoopModel lm = loop_model(ap, loop);
  const int nx = static_cast<int>(lm.open.A.rows());
  const auto open = [&](double w) -> C {
    const C s(0, w);
    const Eigen::MatrixXcd S = s * Eigen::MatrixXcd::Identity(nx, nx) - lm.open.A.cast<C>();
    const C k = (lm.K.cast<C>() * S.partialPivLu().solve(lm.open.B.cast<C>()))(0);
    return k / (lm.tau * s + 1.0) * std::exp(-s * delay);
  };
  LoopMargins m;
  m.gain_margin_db = std::numeric_limits<double>::infinity();
  // a log sweep: the first |L| = 1 crossing downwards, the first phase crossing of −180°
  double prev_w = 1e-3;
  C prev = open(prev_w);
  double phase_prev = std::arg(prev);
  double unwrapped_prev = phase_prev;
  bool crossed = false, gm = false;
  for (int k = 1; k <= 6000; ++k) {
    const double w = 1e-3 * std::pow(10.0, k * 5.0 / 6000);  // 1e-3 .. 1e2 rad/s
    const C v = open(w);
    double ph = std::arg(v);
    while (ph - phase_prev > kPi) ph -= 2 * kPi;
    while (ph - phase_prev < -kPi) ph += 2 * kPi;
    const double unwrapped = unwrapped_prev + (ph - phase_prev);
    if (!crossed && std::abs(prev) >= 1.0 && std::abs(v) < 1.0) {
      crossed = true;
      m.crossover_radps = w;
      m.phase_margin_deg = 180.0 + unwrapped * 180.0 / kPi;
      while (m.phase_margin_deg > 180) m.phase_margin_deg -= 360;
    }
    if (!gm && unwrapped_prev > -kPi && unwrapped <= -kPi) {
      gm = true;
      m.gain_margin_db = -20.0 * std::log10(std::abs(v));
    }
    prev = v;
    prev_w = w;
    phase_prev = ph;
    unwrapped_prev = unwrapped;
  }
  return m;
}

}  // namespace hyperrl::env

namespace hyperrl::env {

std::vector<std::complex<double>> design_poles(const Autopilot& ap, ApLoop loop) {
  const Eigen::MatrixXd A = closed(loop_model(ap, loop));
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  std::vector<std::complex<double>> out;
  for (int i = 0; i < es.eigenvalues().size(); ++i) out.push_back(es.eigenvalues()(i));
  std::sort(out.begin(), out.end(), [](auto a, auto b) { return a.real() > b.real(); });
  return out;
}

}  // namespace hyperrl::env
