// The batched SoA kernel: agrees with the scalar model and the report's trajectories, is
// bit-identical across batch sizes and thread counts, and flags non-finite rows individually.
#include "hyperrl/sim/batch.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/sim/rotation.h"
#include "sim_test_util.h"

using namespace hyperrl::sim;
using simtest::close;

namespace {

/// Row i's initial condition and inputs: case B with row-dependent perturbations.
struct RowSetup {
  StateVector X;
  Command cmd, prev;
  StepInputs in;
  double delay;
};

RowSetup row_setup(std::size_t i) {
  const auto& v = simtest::vectors().at("B_wind_split_ail_dC");
  hyperrl::Rng rng(42, i);
  RowSetup s;
  for (int k = 0; k < 12; ++k) s.X[k] = v.at("x")[k];
  for (int k = 0; k < 5; ++k) s.X[12 + k] = v.at("act")[k];
  for (int k = 3; k < 12; ++k) s.X[k] += 0.05 * (rng.uniform() - 0.5);
  for (int k = 0; k < 4; ++k) s.cmd[k] = v.at("cmd")[k] + 0.02 * (rng.uniform() - 0.5);
  s.cmd[kCmdN] = 100 + 20 * rng.uniform();
  s.prev = s.cmd;
  s.prev[kCmdE] += 0.03;
  for (int k = 0; k < 3; ++k) s.in.wind_ned[k] = 4 * (rng.uniform() - 0.5);
  for (int k = 0; k < 6; ++k) s.in.delta_C[k] = v.at("dC")[k] * rng.uniform();
  const int a = static_cast<int>(i % 4);  // none, A_r, A_l, R stuck in turn
  if (a > 0) {
    const int act = a == 1 ? kActAr : a == 2 ? kActAl : kActR;
    s.in.stuck.stuck[act] = true;
    s.in.stuck.value[act] = 0.1 * (rng.uniform() - 0.5);
  }
  s.delay = 0.04 * rng.uniform();
  return s;
}

BatchSim make_batch(std::size_t n, bool delay, bool outputs = true) {
  BatchSim sim(simtest::cz150(), n, {0.04, delay, outputs});
  for (std::size_t i = 0; i < n; ++i) {
    const RowSetup s = row_setup(i);
    sim.set_state(i, s.X);
    sim.set_command(i, s.cmd);
    for (int k = 0; k < kNumCommands; ++k) sim.cmd_prev[k][i] = s.prev[k];
    sim.set_inputs(i, s.in);
    sim.delay[i] = s.delay;
  }
  return sim;
}

}  // namespace

TEST_CASE("batch layout: padding, alignment, initial state", "[unit][sim]") {
  BatchSim sim(simtest::cz150(), 13);
  CHECK(sim.rows() == 13);
  CHECK(sim.padded_rows() == 16);
  for (int k = 0; k < kStateSize; ++k) CHECK(reinterpret_cast<std::uintptr_t>(sim.x[k]) % 64 == 0);
  CHECK(sim.x[kU][15] == simtest::cz150().p.V_nom);
}

TEST_CASE("a batch row equals the scalar model (plain and delayed step)", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  for (bool delay : {false, true}) {
    BatchSim sim = make_batch(11, delay);
    sim.step();
    for (std::size_t i = 0; i < 11; ++i) {
      const RowSetup s = row_setup(i);
      const StateVector want = delay ? rk4_step_delayed(ac, s.X, s.prev, s.cmd, s.in, 0.04, s.delay)
                                     : rk4_step(ac, s.X, s.cmd, s.in, 0.04);
      const StateVector got = sim.state(i);
      for (int k = 0; k < kStateSize; ++k) {
        INFO("delay " << delay << " row " << i << " k " << k);
        CHECK(close(got[k], want[k], 1e-12, 1e-13));
      }
      // outputs at the new state
      const Vec3 f = specific_force(ac, got, s.in.wind_ned, s.in.delta_C);
      const Vec3 vn = velocity_ned(got);
      AirData air;
      forces_moments(ac, got, s.in.wind_ned, s.in.delta_C, &air);
      CHECK(close(sim.airspeed[i], air.airspeed, 1e-13, 1e-13));
      CHECK(close(sim.alpha[i], air.alpha, 1e-13, 1e-13));
      CHECK(close(sim.beta[i], air.beta, 1e-13, 1e-13));
      for (int k = 0; k < 3; ++k) {
        CHECK(close(sim.f_body[k][i], f[k], 1e-12, 1e-12));
        CHECK(close(sim.v_ned[k][i], vn[k], 1e-13, 1e-13));
      }
      // the new command became the previous one
      for (int k = 0; k < kNumCommands; ++k) CHECK(sim.cmd_prev[k][i] == s.cmd[k]);
    }
  }
}

TEST_CASE("with the propeller's braking floor a batch row equals the scalar model", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150_file();  // the shipped file: floor on
  REQUIRE(ac.thrust_floor);
  const double ns[] = {0.0, 10.0, 25.0, 40.0, 60.0, 96.2, 150.0};
  const std::size_t n = sizeof(ns) / sizeof(ns[0]);
  BatchSim sim(ac, n, {0.04, false, true});
  std::vector<StateVector> X(n);
  std::vector<Command> cmd(n);
  for (std::size_t i = 0; i < n; ++i) {
    X[i] = StateVector{};
    X[i][kU] = 21.0;
    X[i][kPd] = -100.0;
    X[i][kN] = ns[i];
    cmd[i] = Command{0.0, 0.0, 0.0, ns[i]};
    sim.set_state(i, X[i]);
    sim.set_command(i, cmd[i]);
  }
  sim.step();
  int floored = 0;
  for (std::size_t i = 0; i < n; ++i) {
    INFO("n " << ns[i]);
    AirData air;
    forces_moments(ac, X[i], Vec3{}, CoeffVector{}, &air);
    floored += air.thrust == -air.qbar * ac.p.brake_CDA;
    const StateVector want = rk4_step(ac, X[i], cmd[i], StepInputs{}, 0.04);
    const StateVector got = sim.state(i);
    for (int k = 0; k < kStateSize; ++k) CHECK(close(got[k], want[k], 1e-12, 1e-13));
  }
  CHECK(floored >= 3);  // n = 0, 10, 25 rev/s at 21 m/s sit on the floor
}

TEST_CASE("the batch reproduces the report's RK4 trajectory (§5.3, 50 steps)", "[golden][sim]") {
  const auto& v = simtest::vectors().at("B_wind_split_ail_dC");
  const simtest::Csv csv = simtest::read_csv("test/data/sim/cz150_rk4.csv");
  BatchSim sim(simtest::cz150(), 3);
  for (std::size_t i = 0; i < 3; ++i) {
    for (int k = 0; k < 12; ++k) sim.x[k][i] = v.at("x")[k];
    for (int k = 0; k < 5; ++k) sim.x[12 + k][i] = v.at("act")[k];
    for (int k = 0; k < 4; ++k) sim.cmd[k][i] = v.at("cmd")[k];
    for (int k = 0; k < 3; ++k) sim.wind[k][i] = v.at("wind")[k];
    for (int k = 0; k < 6; ++k) sim.delta_C[k][i] = v.at("dC")[k];
    sim.stuck_mask[kActAr][i] = 1.0;
    sim.stuck_value[kActAr][i] = v.at("stuck_ArAlR")[0];
  }
  for (int s = 0; s < 50; ++s) sim.step();
  for (const auto& r : csv.rows) {
    if (r[0] != "B_held_50") continue;
    const int k = std::stoi(r[1]);
    CHECK(close(sim.x[k][1], simtest::num(r[2]), 1e-10, 1e-12));
  }
}

TEST_CASE("batched results are bit-identical for any N and thread count", "[property][sim]") {
  for (bool delay : {false, true}) {
    // reference: N = 37, one thread
    BatchSim ref = make_batch(37, delay);
    for (int s = 0; s < 10; ++s) ref.step();
    for (std::size_t n : {std::size_t(1), std::size_t(8), std::size_t(20), std::size_t(37)}) {
      for (int threads : {1, 2, 3}) {
        hyperrl::ThreadPool pool(threads);
        BatchSim sim = make_batch(n, delay);
        for (int s = 0; s < 10; ++s) sim.step(&pool);
        for (std::size_t i = 0; i < n; ++i) {
          for (int k = 0; k < kStateSize; ++k) {
            INFO("delay " << delay << " N " << n << " threads " << threads << " row " << i);
            CHECK(std::memcmp(&sim.x[k][i], &ref.x[k][i], sizeof(double)) == 0);
          }
          CHECK(std::memcmp(&sim.f_body[2][i], &ref.f_body[2][i], sizeof(double)) == 0);
        }
      }
    }
  }
}

TEST_CASE("step_slice on caller-owned slices equals step()", "[property][sim]") {
  BatchSim a = make_batch(29, true), b = make_batch(29, true);
  a.step();
  b.step_slice(16, 29);
  b.step_slice(0, 16);
  for (std::size_t i = 0; i < 29; ++i)
    for (int k = 0; k < kStateSize; ++k) CHECK(a.x[k][i] == b.x[k][i]);
}

TEST_CASE("a NaN or inf in one aircraft is flagged for that row only", "[property][sim]") {
  BatchSim clean = make_batch(20, true), bad = make_batch(20, true);
  bad.x[kU][3] = std::numeric_limits<double>::quiet_NaN();
  bad.x[kQ][9] = std::numeric_limits<double>::infinity();
  bad.wind[0][17] = std::numeric_limits<double>::quiet_NaN();
  clean.step();
  bad.step();
  for (std::size_t i = 0; i < 20; ++i) {
    const bool expect = i == 3 || i == 9 || i == 17;
    CHECK(bad.nonfinite[i] == (expect ? 1 : 0));
    CHECK(clean.nonfinite[i] == 0);
    if (!expect)
      for (int k = 0; k < kStateSize; ++k) CHECK(bad.x[k][i] == clean.x[k][i]);
  }
}

TEST_CASE("batched stuck actuators hold their value whatever the command", "[unit][sim]") {
  BatchSim sim(simtest::cz150(), 16);
  for (std::size_t i = 0; i < 16; ++i) {
    sim.stuck_mask[kActAl][i] = 1.0;
    sim.stuck_value[kActAl][i] = 0.01 * double(i);
    sim.cmd[kCmdA][i] = (i % 2 ? 1.0 : -1.0);  // beyond saturation too
    sim.cmd[kCmdN][i] = 90;
  }
  for (int s = 0; s < 20; ++s) {
    sim.step();
    for (std::size_t i = 0; i < 16; ++i) CHECK(sim.x[kDAl][i] == 0.01 * double(i));
  }
  for (std::size_t i = 0; i < 16; ++i)
    CHECK(std::abs(sim.x[kDAr][i]) == Approx(simtest::cz150().p.dA_max).epsilon(1e-6));
}

TEST_CASE("batch state round-trips through save_state/load_state", "[unit][sim]") {
  BatchSim a = make_batch(10, true), b = make_batch(10, true);
  a.step();
  const std::string blob = a.save_state();
  b.load_state(blob);
  a.step();
  b.step();
  for (std::size_t i = 0; i < 10; ++i)
    for (int k = 0; k < kStateSize; ++k) CHECK(a.x[k][i] == b.x[k][i]);
  BatchSim c(simtest::cz150(), 3);
  CHECK_THROWS_AS(c.load_state(blob), hyperrl::CheckpointError);
}

TEST_CASE("update_row_outputs sets exactly its rows to the scalar model's outputs", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  BatchSim sim = make_batch(11, true);
  sim.step();
  // move rows 3 and 4 to new states: only they are recomputed, with the scalar maths bit for bit
  const double before = sim.airspeed[5];
  for (std::size_t i : {3u, 4u}) sim.set_state(i, row_setup(i + 20).X);
  sim.x[kU][6] = std::numeric_limits<double>::quiet_NaN();
  sim.update_row_outputs(3, 5);
  CHECK(sim.airspeed[5] == before);
  for (std::size_t i : {3u, 4u}) {
    const RowSetup s = row_setup(i);
    const StateVector X = row_setup(i + 20).X;
    AirData air;
    const ForcesMoments fm = forces_moments(ac, X, s.in.wind_ned, s.in.delta_C, &air);
    const Vec3 vn = velocity_ned(X);
    CHECK(sim.airspeed[i] == air.airspeed);
    CHECK(sim.alpha[i] == air.alpha);
    CHECK(sim.beta[i] == air.beta);
    for (int k = 0; k < 3; ++k) {
      CHECK(sim.f_body[k][i] == fm.force[k] / ac.p.mass);
      CHECK(sim.v_ned[k][i] == vn[k]);
    }
    CHECK(sim.nonfinite[i] == 0);
  }
  // the non-finite flag follows the state
  CHECK(sim.nonfinite[6] == 0);
  sim.update_row_outputs(6, 7);
  CHECK(sim.nonfinite[6] == 1);
}

TEST_CASE("the published rotation helper is R_Ib, its transpose and base + R v", "[unit][sim]") {
  const double phi = 0.3, th = -0.2, psi = 2.1;
  double R[9];
  rot_ned_from_body(std::cos(phi), std::sin(phi), std::cos(th), std::sin(th), std::cos(psi),
                    std::sin(psi), R);
  const auto Rs = rotation_ned_from_body(phi, th, psi);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) CHECK(R[3 * a + b] == Rs[a][b]);
  const double v[3] = {1.5, -2.0, 0.25}, base[3] = {10.0, -3.0, 0.5};
  double n[3], back[3], nb[3];
  ned_from_body(R, v, n);
  body_from_ned(R, n, back);
  ned_from_body_plus(base, R, v, nb);
  for (int k = 0; k < 3; ++k) {
    CHECK(n[k] == Rs[k][0] * v[0] + Rs[k][1] * v[1] + Rs[k][2] * v[2]);
    CHECK(back[k] == Approx(v[k]).margin(1e-14));  // Rᵀ R = I
    CHECK(nb[k] == base[k] + Rs[k][0] * v[0] + Rs[k][1] * v[1] + Rs[k][2] * v[2]);
  }
}
