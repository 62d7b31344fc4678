// The classical autopilot (docs/autopilot.md): its linearisation against the closed-form rows of
// the 6-DOF kinematics and the actuator lags, every loop's step response on the linear model
// against its design model and on the nonlinear simulator against the linear model, the margins
// and poles of the design, and the controller in the environment (row-independent, episode
// resets, the failure-aware form's use of λ).
#include "hyperrl/env/autopilot.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"

using namespace hyperrl;

namespace {

env::Autopilot make(bool aware) {
  const env::EnvConfig cfg;
  return env::Autopilot(cfg, env::load_aircraft(cfg), aware);
}

/// Flies `set` with the autopilot on `rows` rows; the episodes by index.
std::vector<env::EpisodeInfo> fly(bool aware, const env::EpisodeSet& set, int rows) {
  env::EnvConfig cfg;
  cfg.mode = "eval";
  env::Autopilot ap(cfg, env::load_aircraft(cfg), aware);
  env::FlightEnvOptions eo;
  eo.num_envs = rows;
  eo.episodes = set;
  eo.threads = 1;
  env::FlightVecEnv venv(cfg, eo);
  return env::run_episodes(
      venv, set, [&](const float* o, const float* l, int n, float* a) { ap.act(o, l, n, a); }, {},
      [&](const uint8_t* first, int n) { ap.start(first, n); });
}

}  // namespace

TEST_CASE("the linearisation's kinematic and actuator rows are the closed forms", "[unit]") {
  const env::Autopilot ap = make(false);
  const env::Linearization& L = ap.linearization();
  const sim::Aircraft& ac = ap.aircraft();
  const double phi = L.trim.x[sim::kPhi], th = L.trim.x[sim::kTheta];
  const double u = L.trim.x[sim::kU], w = L.trim.x[sim::kW];
  const double tol = 1e-6;
  // Euler-angle rates (ZYX): φ̇ = p + (q sin φ + r cos φ) tan θ, θ̇ = q cos φ − r sin φ
  CHECK(L.A[sim::kPhi][sim::kP] == Approx(1.0).margin(tol));
  CHECK(L.A[sim::kPhi][sim::kQ] == Approx(std::sin(phi) * std::tan(th)).margin(tol));
  CHECK(L.A[sim::kTheta][sim::kQ] == Approx(std::cos(phi)).margin(tol));
  CHECK(L.A[sim::kTheta][sim::kR] == Approx(-std::sin(phi)).margin(tol));
  // position rates (ψ = 0): ṗ_n = u cos θ + ..., ṗ_d = −u sin θ + v sin φ cos θ + w cos φ cos θ
  CHECK(L.A[sim::kPn][sim::kU] == Approx(std::cos(th)).margin(tol));
  CHECK(L.A[sim::kPd][sim::kU] == Approx(-std::sin(th)).margin(tol));
  CHECK(L.A[sim::kPd][sim::kW] == Approx(std::cos(phi) * std::cos(th)).margin(tol));
  CHECK(L.A[sim::kPd][sim::kTheta] ==
        Approx(-u * std::cos(th) - w * std::cos(phi) * std::sin(th)).margin(1e-5));
  // gravity in the body axes: u̇ ∋ −g sin θ
  // first-order actuators: δ̇ = (δ_cmd − δ) / τ
  const double ts = ac.p.tau_surface, tn = ac.p.tau_n;
  CHECK(L.A[sim::kDE][sim::kDE] == Approx(-1.0 / ts).epsilon(1e-6));
  CHECK(L.B[sim::kDE][sim::kCmdE] == Approx(1.0 / ts).epsilon(1e-6));
  CHECK(L.B[sim::kDAl][sim::kCmdA] == Approx(1.0 / ts).epsilon(1e-6));
  CHECK(L.B[sim::kDAr][sim::kCmdA] == Approx(1.0 / ts).epsilon(1e-6));
  CHECK(L.A[sim::kN][sim::kN] == Approx(-1.0 / tn).epsilon(1e-6));
  // the trim is an equilibrium: the rigid-body rates the textbook coefficients come from
  CHECK(L.a_phi2 > 0);
  CHECK(L.a_theta3 < 0);  // trailing edge down pitches the nose down
  CHECK(L.a_V2 > 0);
}

TEST_CASE("every loop's step follows its design model; the nonlinear simulator follows the linear",
          "[unit]") {
  env::Autopilot ap = make(false);
  // loop, step, seconds, tolerance of linear vs design, of nonlinear vs linear (fractions of the
  // step; docs/autopilot.md §3 gives the measured values)
  struct Case {
    env::ApLoop loop;
    double amplitude, seconds, design_tol, nonlinear_tol;
  };
  const Case cases[] = {{env::ApLoop::kRoll, 0.035, 3, 0.20, 0.03},
                        {env::ApLoop::kCrossTrack, 1.0, 15, 0.06, 0.03},
                        {env::ApLoop::kPitch, 0.0175, 3, 0.15, 0.03},
                        {env::ApLoop::kAltitude, 0.2, 20, 0.05, 0.03},
                        {env::ApLoop::kAirspeed, 0.5, 10, 0.20, 0.04},
                        {env::ApLoop::kSideslip, 0.0175, 5, 0.30, 0.03}};
  for (const Case& c : cases) {
    INFO(env::to_string(c.loop));
    const env::StepResponse lin = env::step_response(ap, c.loop, c.amplitude, c.seconds, true);
    const env::StepResponse non = env::step_response(ap, c.loop, c.amplitude, c.seconds, false);
    CHECK(lin.max_error(lin.y_design) < c.design_tol);
    CHECK(non.max_error(lin.y) < c.nonlinear_tol);
    // and the step is reached: the last sample within 10 % of the command
    CHECK(std::abs(lin.y.back() - c.amplitude) < 0.1 * c.amplitude);
  }
}

TEST_CASE("the design's loops are stable with margins", "[unit]") {
  const env::Autopilot ap = make(false);
  for (env::ApLoop loop :
       {env::ApLoop::kRoll, env::ApLoop::kCrossTrack, env::ApLoop::kPitch, env::ApLoop::kAltitude,
        env::ApLoop::kAirspeed, env::ApLoop::kSideslip}) {
    INFO(env::to_string(loop));
    for (const auto& p : env::design_poles(ap, loop)) CHECK(p.real() < 0);
    const env::LoopMargins m = env::loop_margins(ap, loop);
    CHECK(m.phase_margin_deg >= 30.0);
    CHECK(m.gain_margin_db >= 6.0);
  }
}

TEST_CASE("the autopilot flies the environment's episodes alike on any row count", "[unit]") {
  const env::EpisodeSet set{env::Protocol::kStatic, 1, 0, 12};  // the validation seed
  const auto one = fly(false, set, 1), many = fly(false, set, 5);
  REQUIRE(one.size() == 12);
  REQUIRE(many.size() == 12);
  for (std::size_t k = 0; k < one.size(); ++k) {
    INFO("episode " << k);
    CHECK(one[k].maxpe == many[k].maxpe);  // its state resets with each row's episode
    CHECK(one[k].length == many[k].length);
  }
}

TEST_CASE("the autopilot tracks nominal episodes; the failure-aware form uses λ", "[unit]") {
  // validation-seed episodes (never the reported sets)
  const auto nominal = fly(false, env::EpisodeSet{env::Protocol::kNominal, 1, 0, 20}, 20);
  double maxpe = 0;
  int departed = 0;
  for (const auto& e : nominal) {
    maxpe += e.maxpe / static_cast<double>(nominal.size());
    departed += e.departed ? 1 : 0;
  }
  CHECK(maxpe < 15.0);
  CHECK(departed == 0);
  // stuck surfaces: the failure-aware form, given the same episodes, does better on average
  const env::EpisodeSet stat{env::Protocol::kStatic, 1, 0, 40};
  const auto plain = fly(false, stat, 20), aware = fly(true, stat, 20);
  double a = 0, b = 0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    a += plain[k].maxpe;
    b += aware[k].maxpe;
  }
  CHECK(b < a);
  // on a nominal episode (no failure in λ) the two are the same controller
  const auto n1 = fly(true, env::EpisodeSet{env::Protocol::kNominal, 1, 0, 3}, 3);
  for (std::size_t k = 0; k < n1.size(); ++k) CHECK(n1[k].maxpe == nominal[k].maxpe);
}
