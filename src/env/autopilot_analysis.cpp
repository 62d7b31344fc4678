// The classical autopilot's loop checks (docs/autopilot.md): each loop's closed-loop poles, step
// responses and stability margins on its design model.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include "autopilot_models.h"
#include "hyperrl/env/autopilot.h"

namespace hyperrl::env {

using namespace autopilot_detail;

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
