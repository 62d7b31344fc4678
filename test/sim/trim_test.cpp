// Trim solver against the surrogate report's grid (§5.1) and stuck-surface table (§4.5), the
// steady-turn closed forms, and its error reporting.
#include "hyperrl/sim/trim.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>

#include "hyperrl/core/error.h"
#include "sim_test_util.h"

using namespace hyperrl::sim;
using Catch::Matchers::Contains;

TEST_CASE("the 25-point trim grid matches the report (§5.1, tolerances §5.4)", "[golden][sim]") {
  const Aircraft& ac = simtest::cz150();
  const simtest::Csv csv = simtest::read_csv("test/data/sim/cz150_trim_grid.csv");
  const auto grid = solve_trim_grid(ac, 21.0, ac.p.kappa_set, ac.p.gamma_set);
  REQUIRE(grid.size() == 25);
  REQUIRE(csv.rows.size() == 25);
  for (std::size_t i = 0; i < 25; ++i) {
    const auto& row = csv.rows[i];
    auto col = [&](const char* name) { return simtest::num(row[csv.col(name)]); };
    const TrimResult& t = grid[i];
    INFO("kappa " << t.request.kappa << " gamma " << t.request.gamma);
    REQUIRE(t.request.kappa == col("kappa"));
    REQUIRE(t.request.gamma == col("gamma"));
    CHECK(t.residual < 1e-10);
    CHECK(std::abs(t.alpha - col("alpha")) < 1e-7);
    CHECK(std::abs(t.phi - col("phi")) < 1e-7);
    CHECK(std::abs(t.theta - col("theta")) < 1e-7);
    CHECK(std::abs(t.x[kDE] - col("dE")) < 1e-7);
    CHECK(std::abs(t.x[kDAl] - col("dA")) < 1e-7);
    CHECK(t.x[kDAr] == t.x[kDAl]);
    CHECK(std::abs(t.x[kDR] - col("dR")) < 1e-7);
    CHECK(std::abs(t.x[kN] - col("n")) < 1e-5);
    CHECK(std::abs(t.chi_minus_psi - col("chi_minus_psi_rad")) < 1e-7);
    CHECK(std::abs(t.x[kU] - col("u")) < 1e-6);
    CHECK(std::abs(t.x[kW] - col("w")) < 1e-6);
    CHECK(std::abs(t.x[kP] - col("p")) < 1e-7);
    CHECK(std::abs(t.x[kQ] - col("q")) < 1e-7);
    CHECK(std::abs(t.x[kR] - col("r")) < 1e-7);
    CHECK(std::abs(t.thrust - col("T")) < 1e-5);
    CHECK(std::abs(t.torque - col("Q")) < 1e-6);
    // the command reproduces the trim: every derivative but position and heading is ~0
    const StateVector xd = derivatives(ac, t.x, t.cmd, {});
    for (int k : {kU, kV, kW, kP, kQ, kR, kDE, kDAl, kDAr, kDR, kN}) CHECK(std::abs(xd[k]) < 1e-9);
  }
}

TEST_CASE("stuck-surface level trims match the report's §4.5 table", "[golden][sim]") {
  const Aircraft& ac = simtest::cz150();
  const simtest::Csv csv = simtest::read_csv("test/data/sim/cz150_stuck_level.csv");
  REQUIRE(csv.rows.size() == 12);
  constexpr double deg = 57.29577951308232;
  for (const auto& row : csv.rows) {
    TrimRequest r;
    r.airspeed = 21.0;
    r.mode = row[0] == "right_aileron"  ? TrimMode::kStuckRightAileron
             : row[0] == "left_aileron" ? TrimMode::kStuckLeftAileron
                                        : TrimMode::kStuckRudder;
    r.stuck_lambda = simtest::num(row[1]);
    INFO(row[0] << " lambda " << r.stuck_lambda);
    const TrimResult t = solve_trim(ac, r);
    CHECK(t.residual < 1e-10);
    // printed to 2 decimals (deg, rev/s) and 4 decimals (rad): half a unit of the last digit
    CHECK(std::abs(t.beta * deg - simtest::num(row[2])) <= 0.005 + 1e-9);
    CHECK(std::abs(t.phi * deg - simtest::num(row[3])) <= 0.005 + 1e-9);
    CHECK(std::abs(t.x[kDE] - simtest::num(row[4])) <= 5e-5 + 1e-12);
    CHECK(std::abs(t.x[kDAl] - simtest::num(row[5])) <= 5e-5 + 1e-12);
    CHECK(std::abs(t.x[kDAr] - simtest::num(row[6])) <= 5e-5 + 1e-12);
    CHECK(std::abs(t.x[kDR] - simtest::num(row[7])) <= 5e-5 + 1e-12);
    CHECK(std::abs(t.x[kN] - simtest::num(row[8])) <= 0.005 + 1e-9);
  }
}

TEST_CASE("a steady turn has radius 1/kappa and bank near atan(V^2 kappa / g)", "[property][sim]") {
  const Aircraft& ac = simtest::cz150();
  for (double gamma : {0.0, 0.11}) {
    TrimRequest r;
    r.airspeed = 21.0;
    r.kappa = 0.02;
    r.gamma = gamma;
    const TrimResult t = solve_trim(ac, r);
    // fly the trim open loop for one full turn and fit the horizontal circle
    const double period = 2 * M_PI / t.psi_dot;
    const int steps = static_cast<int>(period / 0.04);
    StateVector X = t.x;
    double cn = 0, ce = 0;
    std::vector<std::pair<double, double>> pts;
    for (int k = 0; k < steps; ++k) {
      X = rk4_step(ac, X, t.cmd, {}, 0.04);
      pts.emplace_back(X[kPn], X[kPe]);
      cn += X[kPn], ce += X[kPe];
    }
    cn /= steps, ce /= steps;
    double rad = 0;
    for (auto& p : pts) rad += std::hypot(p.first - cn, p.second - ce);
    rad /= steps;
    INFO("gamma " << gamma << " radius " << rad << " final climb " << -X[kPd] / (steps * 0.04));
    CHECK(std::abs(rad - 1 / r.kappa) / (1 / r.kappa) < 0.01);
    CHECK(-X[kPd] / (steps * 0.04) == Approx(21.0 * std::sin(gamma)).margin(0.02));
    const double bank = std::atan(21.0 * 21.0 * r.kappa / ac.p.g);
    CHECK(std::abs(t.phi - bank) < 3.0 / 57.29577951308232);
    // the trim's turn-rate closure: horizontal speed / turn rate = 1/kappa exactly
    CHECK(std::hypot(t.velocity_ned[0], t.velocity_ned[1]) / t.psi_dot ==
          Approx(1 / r.kappa).epsilon(1e-9));
  }
}

TEST_CASE("straight-flight specific force is minus gravity in body axes", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  TrimRequest r;
  r.gamma = 0.11;
  const TrimResult t = solve_trim(ac, r);
  const double g = ac.p.g;
  CHECK(t.specific_force[0] == Approx(g * std::sin(t.theta)).margin(1e-10));
  CHECK(t.specific_force[1] == Approx(-g * std::cos(t.theta) * std::sin(t.phi)).margin(1e-10));
  CHECK(t.specific_force[2] == Approx(-g * std::cos(t.theta) * std::cos(t.phi)).margin(1e-10));
}

TEST_CASE("trim failures name the case", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  TrimRequest r;
  r.airspeed = 21.0;
  r.mode = TrimMode::kStuckRightAileron;
  r.stuck_lambda = -1.0;  // the other aileron would need 103 % (report §4.5)
  CHECK_THROWS_WITH(solve_trim(ac, r),
                    Contains("V = 21 m/s") && Contains("right_aileron stuck at lambda = -1") &&
                        Contains("left aileron dA_l") && Contains("outside its limits"));
  r.mode = TrimMode::kStuckRudder;
  r.stuck_lambda = 0.75;  // |beta| = 17.2 deg > 15 deg
  CHECK_THROWS_WITH(solve_trim(ac, r), Contains("rudder") && Contains("sideslip"));
  TrimRequest slow;
  slow.airspeed = 6.0;  // below the stall speed (10.4 m/s)
  CHECK_THROWS_AS(solve_trim(ac, slow), hyperrl::SolverError);
  CHECK_THROWS_WITH(solve_trim(ac, slow), Contains("no trim at V = 6 m/s, kappa = 0"));
}

TEST_CASE("continuation reaches trims a cold start misses", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  TrimRequest r;
  r.kappa = 0.02;
  r.gamma = 0.21;
  r.mode = TrimMode::kStuckLeftAileron;
  r.stuck_lambda = -0.5;
  TrimOptions opt;
  const TrimResult t = solve_trim(ac, r, opt);
  CHECK(t.residual < 1e-10);
  CHECK(t.x[kDAl] == -0.5 * ac.p.dA_max);
  CHECK(std::abs(t.cmd[kCmdA] - t.x[kDAr]) == 0.0);
}

TEST_CASE("the printed grid table equals the report's §4.2 table", "[golden][sim]") {
  const Aircraft& ac = simtest::cz150();
  const auto grid = solve_trim_grid(ac, 21.0, ac.p.kappa_set, ac.p.gamma_set);
  std::istringstream ours(trim_table(ac, grid));
  std::ifstream theirs(simtest::source_path("test/data/sim/cz150_trim_table.md"));
  std::string line, want;
  std::getline(ours, line);  // header
  std::getline(ours, line);  // separator
  int rows = 0;
  // every cell but the last (the residual, which is solver-specific)
  auto strip = [](const std::string& s) { return s.substr(0, s.rfind('|', s.size() - 2)); };
  while (std::getline(theirs, want)) {
    REQUIRE(std::getline(ours, line));
    CHECK(strip(line) == strip(want));
    ++rows;
  }
  CHECK(rows == 25);
}
