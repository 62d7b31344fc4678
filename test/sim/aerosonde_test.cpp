// Beard & McLain's Aerosonde against the published mavsim_public checks (docs/model.md §1;
// test/data/sim/README.md): chap4_check.py forces/moments and chap5_check.py trim at 25 m/s.
// mavsim's throttle goes through a voltage motor model; the tests use that model to convert between
// δt and our propeller speed n (test/data/sim/README.md).
#include <catch2/catch.hpp>
#include <cmath>

#include "hyperrl/sim/dynamics.h"
#include "hyperrl/sim/trim.h"
#include "sim_test_util.h"

using namespace hyperrl::sim;
using simtest::close;

namespace {

// mavsim_public aerosonde_parameters.py motor constants (not part of our model)
constexpr double kKV = 145.0;                          // rpm/V
const double kKQ = (1.0 / kKV) * 60.0 / (2.0 * M_PI);  // N m/A = V s/rad
constexpr double kRmotor = 0.042;                      // ohm
constexpr double kI0 = 1.5;                            // A
constexpr double kVmax = 3.7 * 12;                     // V

// Quadratic a Ω² + b Ω + c = 0 of the motor/propeller torque balance, c without the voltage term.
void motor_quadratic(const AircraftParams& p, double Va, double& a, double& b, double& c0) {
  const double D = p.D_prop;
  a = p.C_Q0 * p.rho * std::pow(D, 5) / ((2 * M_PI) * (2 * M_PI));
  b = (p.C_Q1 * p.rho * std::pow(D, 4) / (2 * M_PI)) * Va + kKQ * kKQ / kRmotor;
  c0 = p.C_Q2 * p.rho * std::pow(D, 3) * Va * Va + kKQ * kI0;
}

/// mavsim: throttle -> propeller speed n [rev/s] at airspeed Va.
double n_from_throttle(const AircraftParams& p, double Va, double delta_t) {
  double a, b, c0;
  motor_quadratic(p, Va, a, b, c0);
  const double c = c0 - (kKQ / kRmotor) * kVmax * delta_t;
  const double omega = (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
  return omega / (2 * M_PI);
}

/// The inverse: the throttle whose steady motor speed is n.
double throttle_from_n(const AircraftParams& p, double Va, double n) {
  double a, b, c0;
  motor_quadratic(p, Va, a, b, c0);
  const double omega = 2 * M_PI * n;
  const double c = -(a * omega * omega + b * omega);
  return (c0 - c) * kRmotor / kKQ / kVmax;
}

double check_value(const char* check, const char* q) {
  static const simtest::Csv csv = simtest::read_csv("test/data/sim/aerosonde_mavsim_checks.csv");
  for (const auto& r : csv.rows)
    if (r[0] == check && r[1] == q) return simtest::num(r[2]);
  throw std::runtime_error("no check value");
}

}  // namespace

TEST_CASE("Aerosonde forces and moments match mavsim chap4_check case 1", "[golden][sim]") {
  const Aircraft& ac = simtest::aerosonde();
  const AircraftParams& p = ac.p;
  StateVector X{};
  X[kPd] = -100.0;
  X[kU] = 25.0;
  X[kDE] = -0.2, X[kDAl] = X[kDAr] = 0.0, X[kDR] = 0.005;
  X[kN] = n_from_throttle(p, 25.0, 0.5);
  CHECK(throttle_from_n(p, 25.0, X[kN]) == Approx(0.5).epsilon(1e-12));
  AirData air;
  const ForcesMoments fm = forces_moments(ac, X, {0, 0, 0}, {}, &air);
  auto c = [](const char* q) { return check_value("chap4_case1", q); };
  CHECK(close(air.thrust, c("T_p"), 1e-10, 1e-12));
  CHECK(close(air.torque, c("Q_p"), 1e-10, 1e-12));
  // mavsim's printed forces include gravity: level attitude -> +m g along z_b
  CHECK(close(fm.force[0], c("fx"), 1e-10, 1e-12));
  CHECK(close(fm.force[1], c("fy"), 1e-10, 1e-12));
  CHECK(close(fm.force[2] + p.mass * p.g, c("fz"), 1e-10, 1e-12));
  CHECK(close(fm.moment[0], c("Mx"), 1e-10, 1e-12));
  CHECK(close(fm.moment[1], c("My"), 1e-10, 1e-12));
  CHECK(close(fm.moment[2], c("Mz"), 1e-10, 1e-12));
}

TEST_CASE("Aerosonde trim at 25 m/s matches mavsim chap5_check", "[golden][sim]") {
  const Aircraft& ac = simtest::aerosonde();
  TrimRequest r;
  r.airspeed = 25.0;
  const TrimResult t = solve_trim(ac, r);
  CHECK(t.residual < 1e-10);
  const double dt = throttle_from_n(ac.p, 25.0, t.x[kN]);
  INFO("alpha " << t.alpha << " theta " << t.theta << " phi " << t.phi << " dE " << t.x[kDE]
                << " dA " << t.x[kDAl] << " dR " << t.x[kDR] << " dt " << dt);
  auto pub = [](const char* q) { return check_value("chap5_trim_25", q); };
  auto exact = [](const char* q) { return check_value("chap5_trim_25_exact", q); };
  // published (SLSQP, small residual) within the tolerances of test/data/sim/README.md
  CHECK(std::abs(t.alpha - pub("alpha")) <= 2e-4);
  CHECK(std::abs(t.theta - pub("theta")) <= 2e-4);
  CHECK(std::abs(t.x[kDE] - pub("delta_e")) <= 5e-4);
  CHECK(std::abs(dt - pub("delta_t")) <= 1e-3);
  CHECK(std::abs(t.x[kDAl] - pub("delta_a")) <= 1e-3);
  CHECK(std::abs(t.x[kDR] - pub("delta_r")) <= 1e-3);
  // the exact root of our trim equations (test/data/sim/README.md)
  CHECK(std::abs(t.alpha - exact("alpha")) <= 1e-6);
  CHECK(std::abs(t.x[kDE] - exact("delta_e")) <= 1e-6);
  CHECK(std::abs(dt - exact("delta_t")) <= 1e-6);
}
