// Scalar dynamics against the surrogate report's regression data (§5.2, §5.3, tolerances §5.4)
// and against closed forms and invariants (RK4 order, energy, mirror symmetry, stuck actuators).
#include "hyperrl/sim/dynamics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "sim_test_util.h"

using namespace hyperrl::sim;
using simtest::close;

namespace {

struct Case {
  StateVector X{};
  Command cmd{};
  StepInputs in;
};

Case load_case(const std::string& name) {
  const auto& v = simtest::vectors().at(name);
  Case c;
  for (int i = 0; i < 12; ++i) c.X[i] = v.at("x")[i];
  for (int i = 0; i < 5; ++i) c.X[12 + i] = v.at("act")[i];
  for (int i = 0; i < 4; ++i) c.cmd[i] = v.at("cmd")[i];
  for (int i = 0; i < 3; ++i) c.in.wind_ned[i] = v.at("wind")[i];
  for (int i = 0; i < 6; ++i) c.in.delta_C[i] = v.at("dC")[i];
  const auto& st = v.at("stuck_ArAlR");  // (A_r, A_l, R), NaN = not stuck
  const int acts[3] = {kActAr, kActAl, kActR};
  for (int k = 0; k < 3; ++k) {
    if (!std::isnan(st[k])) {
      c.in.stuck.stuck[acts[k]] = true;
      c.in.stuck.value[acts[k]] = st[k];
    }
  }
  return c;
}

// §5.4: relative 1e-12, or absolute 1e-12 for values below 1
bool close12(double a, double b) { return close(a, b, 1e-12, 1e-12); }

const char* kCases[] = {"A_level_trim", "B_wind_split_ail_dC", "C_high_alpha_low_n"};

}  // namespace

TEST_CASE("forces, moments and derivatives match the surrogate report's vectors (§5.2)",
          "[golden][sim]") {
  const Aircraft& ac = simtest::cz150();
  for (const char* name : kCases) {
    INFO("case " << name);
    const Case c = load_case(name);
    const auto& v = simtest::vectors().at(name);
    AirData air;
    const ForcesMoments fm = forces_moments(ac, c.X, c.in.wind_ned, c.in.delta_C, &air);
    const double airv[6] = {air.airspeed, air.alpha, air.beta, air.thrust, air.torque, air.Jinv};
    for (int i = 0; i < 6; ++i) CHECK(close12(airv[i], v.at("air")[i]));
    for (int i = 0; i < 6; ++i) CHECK(close12(air.C_aero[i], v.at("C")[i]));
    for (int i = 0; i < 3; ++i) {
      CHECK(close12(fm.force[i], v.at("F")[i]));
      CHECK(close12(fm.moment[i], v.at("M")[i]));
    }
    const StateVector xd = derivatives(ac, c.X, c.cmd, c.in);
    for (int i = 0; i < kStateSize; ++i) {
      INFO("xdot[" << i << "] = " << xd[i] << " vs " << v.at("xdot")[i]);
      CHECK(close12(xd[i], v.at("xdot")[i]));
    }
  }
}

TEST_CASE("the propeller's braking floor: T = max(T_fit, -q̄ brake_CDA), nothing else changes",
          "[sim]") {
  const Aircraft& fit = simtest::cz150();
  const Aircraft& floored = simtest::cz150_file();
  REQUIRE(floored.p.brake_CDA == 0.015);
  REQUIRE(fit.p.brake_CDA == 0.0);
  // level flight at 21 m/s along x_b, calm air; propeller speed n (state 16)
  auto air_at = [](const Aircraft& ac, double n, double u, ForcesMoments* fm) {
    StateVector X{};
    X[3] = u;
    X[16] = n;
    AirData air;
    *fm = forces_moments(ac, X, Vec3{}, CoeffVector{}, &air);
    return air;
  };
  const double rho = fit.p.rho, D = fit.p.D_prop;
  for (double u : {15.0, 21.0, 30.0}) {
    const double qbar = 0.5 * rho * u * u;
    for (double n : {0.0, 10.0, 20.0, 40.0, 96.0, 150.0}) {
      INFO("u " << u << " n " << n);
      ForcesMoments a, b;
      const AirData fa = air_at(fit, n, u, &a), fb = air_at(floored, n, u, &b);
      // the fit, written out: T = ρ D² (C_T0 (nD)² + C_T1 nD V + C_T2 V²)
      const double nD = n * D;
      const double T_fit =
          rho * D * D * (fit.p.C_T0 * nD * nD + fit.p.C_T1 * nD * u + fit.p.C_T2 * u * u);
      CHECK(fa.thrust == Approx(T_fit).epsilon(1e-12));
      const double T_want = std::max(T_fit, -qbar * 0.015);
      CHECK(fb.thrust == Approx(T_want).epsilon(1e-12));
      CHECK(fb.torque == fa.torque);  // the torque keeps its fit
      // the floor moves the force along the thrust line only
      const double dT = fb.thrust - fa.thrust;
      CHECK(b.force[0] - a.force[0] == Approx(dT * floored.cos_eps_T).margin(1e-12));
      CHECK(b.force[1] - a.force[1] == Approx(dT * floored.sin_eps_T).margin(1e-12));
      CHECK(b.force[2] == a.force[2]);
    }
  }
  // at 21 m/s the fit gives -9.6 N with the propeller stopped; the floor -4.05 N
  ForcesMoments fm;
  CHECK(air_at(fit, 0.0, 21.0, &fm).thrust == Approx(-9.63).margin(0.01));
  CHECK(air_at(floored, 0.0, 21.0, &fm).thrust == Approx(-0.5 * 1.225 * 441.0 * 0.015));
  // trims are above the floor: the level trim's n gives the same thrust with and without it
  CHECK(air_at(floored, 96.2, 21.0, &fm).thrust == air_at(fit, 96.2, 21.0, &fm).thrust);
}

TEST_CASE("stall point of the blended lift curve", "[sim]") {
  const Aircraft& ac = simtest::cz150();
  const StallPoint s = stall_point(ac);
  // an independent evaluation of B&M eq. 4.9 around the peak: C_L(α ± 1e-4) < C_L(α)
  auto cl = [&](double a) {
    const AircraftParams& p = ac.p;
    const double e1 = std::exp(-p.M_blend * (a - p.alpha0)),
                 e2 = std::exp(p.M_blend * (a + p.alpha0));
    const double sg = (1 + e1 + e2) / ((1 + e1) * (1 + e2));
    return (1 - sg) * (p.CL_0 + p.CL_alpha * a) + sg * 2 * std::sin(a) * std::sin(a) * std::cos(a);
  };
  CHECK(s.alpha == Approx(0.2304).margin(1e-4));
  CHECK(s.CL_max == Approx(cl(s.alpha)).epsilon(1e-12));
  CHECK(cl(s.alpha - 1e-4) < s.CL_max);
  CHECK(cl(s.alpha + 1e-4) < s.CL_max);
  CHECK(s.V_stall == Approx(std::sqrt(2 * 5.5 * ac.p.g / (1.225 * 0.6794 * s.CL_max))));
  CHECK(s.V_stall == Approx(10.415).margin(0.01));
}

TEST_CASE("RK4 trajectories match the surrogate report (§5.3)", "[golden][sim]") {
  const Aircraft& ac = simtest::cz150();
  const simtest::Csv csv = simtest::read_csv("test/data/sim/cz150_rk4.csv");
  auto expected = [&](const std::string& name) {
    StateVector X{};
    for (const auto& r : csv.rows)
      if (r[0] == name) X[std::stoi(r[1])] = simtest::num(r[2]);
    return X;
  };
  SECTION("level trim + elevator step, 25 steps") {
    Case c = load_case("A_level_trim");
    c.cmd[kCmdE] += 0.02;
    StateVector X = c.X;
    for (int k = 0; k < 25; ++k) X = rk4_step(ac, X, c.cmd, c.in, 0.04);
    const StateVector want = expected("A_dE_step_25");
    for (int i = 0; i < kStateSize; ++i) {
      INFO("X[" << i << "] = " << X[i] << " vs " << want[i]);
      CHECK(close(X[i], want[i], 1e-10, 1e-12));
    }
  }
  SECTION("case B held (wind, Δ_C, stuck right aileron), 50 steps") {
    const Case c = load_case("B_wind_split_ail_dC");
    StateVector X = c.X;
    for (int k = 0; k < 50; ++k) X = rk4_step(ac, X, c.cmd, c.in, 0.04);
    const StateVector want = expected("B_held_50");
    for (int i = 0; i < kStateSize; ++i) {
      INFO("X[" << i << "] = " << X[i] << " vs " << want[i]);
      CHECK(close(X[i], want[i], 1e-10, 1e-12));
    }
  }
}

TEST_CASE("propeller J-form equals the dimensional form; Γ-form equals J^-1(Jω×ω + M)",
          "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  const AircraftParams& p = ac.p;
  for (const char* name : kCases) {
    const Case c = load_case(name);
    AirData air;
    const ForcesMoments fm = forces_moments(ac, c.X, c.in.wind_ned, c.in.delta_C, &air);
    // T = rho n^2 D^4 C_T(J), Q = rho n^2 D^5 C_Q(J), J = V/(nD)
    const double n = c.X[kN], D = p.D_prop, J = air.airspeed / (n * D);
    const double T = p.rho * n * n * std::pow(D, 4) * (p.C_T0 + p.C_T1 * J + p.C_T2 * J * J);
    const double Q = p.rho * n * n * std::pow(D, 5) * (p.C_Q0 + p.C_Q1 * J + p.C_Q2 * J * J);
    CHECK(close(air.thrust, T, 1e-13, 0.0));
    CHECK(close(air.torque, Q, 1e-13, 0.0));
    // rigid body: omega_dot = J^-1 (J omega x omega + M) with B&M's inertia sign
    Eigen::Matrix3d Jm;
    Jm << p.Jxx, 0, -p.Jxz, 0, p.Jyy, 0, -p.Jxz, 0, p.Jzz;
    const Eigen::Vector3d w(c.X[kP], c.X[kQ], c.X[kR]);
    const Eigen::Vector3d M(fm.moment[0], fm.moment[1], fm.moment[2]);
    const Eigen::Vector3d wd = Jm.inverse() * ((Jm * w).cross(w) + M);
    const StateVector xd = derivatives(ac, c.X, c.cmd, c.in);
    for (int i = 0; i < 3; ++i) CHECK(std::abs(xd[kP + i] - wd[i]) < 1e-12);
  }
}

TEST_CASE("RK4 global error falls about 16x when dt halves", "[property][sim]") {
  const Aircraft& ac = simtest::cz150();
  const Case c = load_case("B_wind_split_ail_dC");
  auto run = [&](double dt) {
    StateVector X = c.X;
    const int steps = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < steps; ++k) X = rk4_step(ac, X, c.cmd, c.in, dt);
    return X;
  };
  const StateVector ref = run(0.04 / 64);
  auto err = [&](double dt) {
    const StateVector X = run(dt);
    double e = 0;
    for (int i = 0; i < kStateSize; ++i) e = std::max(e, std::abs(X[i] - ref[i]));
    return e;
  };
  const double e1 = err(0.04), e2 = err(0.02), e3 = err(0.01);
  INFO("errors " << e1 << " " << e2 << " " << e3);
  CHECK(e1 / e2 > 12.0);
  CHECK(e1 / e2 < 20.0);
  CHECK(e2 / e3 > 14.0);
  CHECK(e2 / e3 < 18.0);
}

TEST_CASE("specific energy is conserved with aerodynamics and thrust off", "[property][sim]") {
  AircraftParams p = simtest::cz150().p;
  p.rho = 0.0;  // q̄ = 0, T = Q = 0: gravity only
  const Aircraft ac(p);
  StateVector X{};
  X[kPd] = -100;
  X[kU] = 20, X[kV] = 3, X[kW] = -2;
  X[kPhi] = 0.3, X[kTheta] = 0.2, X[kPsi] = -0.4;
  X[kP] = 0.5, X[kQ] = -0.3, X[kR] = 0.2;
  auto energy = [&](const StateVector& x) {
    return 0.5 * (x[kU] * x[kU] + x[kV] * x[kV] + x[kW] * x[kW]) - p.g * x[kPd];
  };
  auto rot_energy = [&](const StateVector& x) {
    return 0.5 * (p.Jxx * x[kP] * x[kP] + p.Jyy * x[kQ] * x[kQ] + p.Jzz * x[kR] * x[kR]) -
           p.Jxz * x[kP] * x[kR];
  };
  const double E0 = energy(X), R0 = rot_energy(X);
  for (int k = 0; k < 250; ++k) X = rk4_step(ac, X, {}, {}, 0.01);
  CHECK(std::abs(energy(X) - E0) / E0 < 1e-8);
  CHECK(std::abs(rot_energy(X) - R0) / R0 < 1e-8);
  CHECK(X[kPd] != -100.0);  // it really moved
}

TEST_CASE("mirror symmetry with the propeller terms zeroed", "[property][sim]") {
  AircraftParams p = simtest::cz150().p;
  p.spin = 0.0;   // no torque reaction
  p.eps_T = 0.0;  // thrust along x_b
  const Aircraft ac(p);
  const Case c = load_case("B_wind_split_ail_dC");
  // mirror in the x-z plane: lateral quantities change sign, the ailerons swap sides
  auto mirror = [](const StateVector& x) {
    StateVector m = x;
    m[kPe] = -x[kPe], m[kV] = -x[kV], m[kPhi] = -x[kPhi], m[kPsi] = -x[kPsi];
    m[kP] = -x[kP], m[kR] = -x[kR];
    m[kDAl] = -x[kDAr], m[kDAr] = -x[kDAl], m[kDR] = -x[kDR];
    return m;
  };
  StepInputs in;  // no failure, mirrored wind and Δ_C
  in.wind_ned = c.in.wind_ned;
  in.delta_C = c.in.delta_C;
  StepInputs im = in;
  im.wind_ned[1] = -in.wind_ned[1];
  im.delta_C[1] = -in.delta_C[1], im.delta_C[3] = -in.delta_C[3], im.delta_C[5] = -in.delta_C[5];
  const Command cm = {c.cmd[0], -c.cmd[1], -c.cmd[2], c.cmd[3]};
  StateVector X = c.X, Xm = mirror(c.X);
  for (int k = 0; k < 25; ++k) {
    X = rk4_step(ac, X, c.cmd, in, 0.04);
    Xm = rk4_step(ac, Xm, cm, im, 0.04);
  }
  const StateVector back = mirror(Xm);
  for (int i = 0; i < kStateSize; ++i) CHECK(std::abs(back[i] - X[i]) < 1e-11);
  // and with the propeller terms on, the airframe is not symmetric
  const Aircraft full = simtest::cz150();
  const StateVector d1 = derivatives(full, c.X, c.cmd, in);
  const StateVector d2 = mirror(derivatives(full, mirror(c.X), cm, im));
  CHECK(std::abs(d1[kP] - d2[kP]) > 1e-3);
}

TEST_CASE("a stuck surface holds its value exactly and ignores commands", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  Case c = load_case("B_wind_split_ail_dC");
  c.X[kDAr] = 0.3;  // state elsewhere: the step must jump it to the stuck value
  Command other = c.cmd;
  other[kCmdA] = -0.4;
  StateVector X1 = c.X, X2 = c.X;
  for (int k = 0; k < 25; ++k) {
    X1 = rk4_step(ac, X1, c.cmd, c.in, 0.04);
    X2 = rk4_step(ac, X2, other, c.in, 0.04);
    CHECK(X1[kDAr] == c.in.stuck.value[kActAr]);
    CHECK(X2[kDAr] == c.in.stuck.value[kActAr]);
  }
  CHECK(X1[kDAl] != X2[kDAl]);  // the healthy aileron follows its command
}

TEST_CASE("split ailerons: equal deflections act as one; swapping L/R flips only δA_diff",
          "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  Case c = load_case("B_wind_split_ail_dC");
  AirData a1, a2;
  StateVector X = c.X;
  X[kDAl] = 0.06, X[kDAr] = -0.02;
  StateVector Xs = X;
  Xs[kDAl] = -0.02, Xs[kDAr] = 0.06;
  forces_moments(ac, X, c.in.wind_ned, c.in.delta_C, &a1);
  forces_moments(ac, Xs, c.in.wind_ned, c.in.delta_C, &a2);
  for (int i : {0, 1, 2, 3, 5}) CHECK(a1.C_aero[i] == Approx(a2.C_aero[i]).epsilon(1e-14));
  CHECK(a1.C_aero[4] - a2.C_aero[4] ==
        Approx(ac.p.Cm_dA_diff * ((-0.02 - 0.06) - (0.06 + 0.02))).epsilon(1e-12));
  // δA_l = δA_r = δA: the rolling moment is Cl_dA δA
  StateVector Xe = X, Xz = X;
  Xe[kDAl] = Xe[kDAr] = 0.05;
  Xz[kDAl] = Xz[kDAr] = 0.0;
  AirData ae, az;
  forces_moments(ac, Xe, c.in.wind_ned, c.in.delta_C, &ae);
  forces_moments(ac, Xz, c.in.wind_ned, c.in.delta_C, &az);
  CHECK(ae.C_aero[3] - az.C_aero[3] == Approx(ac.p.Cl_dA * 0.05).epsilon(1e-12));
  CHECK(ae.C_aero[4] == Approx(az.C_aero[4]).epsilon(1e-14));
}

TEST_CASE("commands are clipped before the lag; the delayed step has the right limits",
          "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  const Case c = load_case("C_high_alpha_low_n");
  const StateVector xd = derivatives(ac, c.X, c.cmd, c.in);
  CHECK(xd[kN] == Approx(-c.X[kN] / ac.p.tau_n).epsilon(1e-15));  // n_cmd < 0 -> 0
  CHECK(xd[kDE] == Approx((ac.p.dE_max - c.X[kDE]) / ac.p.tau_surface).epsilon(1e-15));
  // delay d = 0 is the plain step; d = dt is the plain step with the previous command
  const Case b = load_case("B_wind_split_ail_dC");
  Command prev = b.cmd;
  prev[kCmdE] = 0.1;
  const StateVector s0 = rk4_step_delayed(ac, b.X, prev, b.cmd, b.in, 0.04, 0.0);
  const StateVector s1 = rk4_step(ac, b.X, b.cmd, b.in, 0.04);
  const StateVector s2 = rk4_step_delayed(ac, b.X, prev, b.cmd, b.in, 0.04, 0.04);
  const StateVector s3 = rk4_step(ac, b.X, prev, b.in, 0.04);
  for (int i = 0; i < kStateSize; ++i) {
    CHECK(s0[i] == s1[i]);
    CHECK(s2[i] == s3[i]);
  }
  // in between, the elevator ends between the two
  const StateVector sh = rk4_step_delayed(ac, b.X, prev, b.cmd, b.in, 0.04, 0.02);
  CHECK(sh[kDE] > s1[kDE]);
  CHECK(sh[kDE] < s3[kDE]);
}

TEST_CASE(
    "sideslip and rudder drag: ΔC_D = C_Dβ2 β² + C_DδR2 δR² along the drag axis only; "
    "rudder pitch: ΔC_m = C_mδR2 δR²",
    "[sim]") {
  const Aircraft& base = simtest::cz150();
  REQUIRE(base.p.CD_beta2 == 0.0);
  REQUIRE(base.p.CD_dR2 == 0.0);
  REQUIRE(base.p.Cm_dR2 == 0.0);
  AircraftParams p = base.p;
  p.CD_beta2 = 0.2;
  p.CD_dR2 = 0.1;
  const Aircraft dragged(p);
  AircraftParams pm = base.p;
  pm.Cm_dR2 = -0.7;
  const Aircraft pitched(pm);
  StateVector X{};
  X[kU] = 20.0, X[kV] = 3.0, X[kW] = 1.5;  // sideslip and angle of attack
  X[kP] = 0.1, X[kR] = -0.05;
  X[kDR] = 0.2, X[kDE] = -0.03, X[kN] = 90.0;
  AirData air;
  const ForcesMoments a = forces_moments(base, X, Vec3{}, CoeffVector{}, &air);
  const ForcesMoments b = forces_moments(dragged, X, Vec3{}, CoeffVector{});
  // closed form, independent of the model's code path: V, α, β of the body velocity
  const double V = std::sqrt(20.0 * 20.0 + 3.0 * 3.0 + 1.5 * 1.5);
  const double alpha = std::atan2(1.5, 20.0), beta = std::asin(3.0 / V);
  REQUIRE(air.beta == Approx(beta).epsilon(1e-14));
  const double qS = 0.5 * p.rho * V * V * p.S;
  const double dCD = 0.2 * beta * beta + 0.1 * 0.2 * 0.2;
  CHECK(b.force[0] - a.force[0] == Approx(-qS * dCD * std::cos(alpha)).epsilon(1e-10));
  CHECK(b.force[1] == a.force[1]);
  CHECK(b.force[2] - a.force[2] == Approx(-qS * dCD * std::sin(alpha)).epsilon(1e-10));
  for (int k = 0; k < 3; ++k) CHECK(b.moment[k] == a.moment[k]);
  // the pitch term: M_y = q̄ S c ΔC_m, nothing else changes
  const ForcesMoments m = forces_moments(pitched, X, Vec3{}, CoeffVector{});
  for (int k = 0; k < 3; ++k) CHECK(m.force[k] == a.force[k]);
  CHECK(m.moment[0] == a.moment[0]);
  CHECK(m.moment[1] - a.moment[1] == Approx(qS * p.c * -0.7 * 0.2 * 0.2).epsilon(1e-10));
  CHECK(m.moment[2] == a.moment[2]);
}
