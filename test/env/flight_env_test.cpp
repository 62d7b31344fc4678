// The path-following environment (docs/model.md §4–§8): observation layout and bounds, reward at
// trim, the control margin, scenarios and flutter statistics, the virtual vehicle, determinism
// across thread counts and actions, and divergence handling.
#include "hyperrl/env/flight_env.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <vector>

#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/env/command_smoothness.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/path_error_stats.h"
#include "hyperrl/sim/aircraft.h"

using namespace hyperrl;
using namespace hyperrl::env;

namespace {

const sim::Aircraft& aircraft() {
  static const sim::Aircraft ac = sim::load_aircraft(std::string(HYPERRL_SOURCE_DIR) +
                                                     "/configs/aircraft/cz150_surrogate.yaml");
  return ac;
}
const std::shared_ptr<const PrimitiveTable>& table() {
  static const auto t = std::make_shared<const PrimitiveTable>(aircraft(), PathConfig{});
  return t;
}

/// Output buffers of one env.
struct Buffers {
  std::vector<float> obs, lam, rew, fobs, flam;
  std::vector<uint8_t> term, trunc;
  explicit Buffers(int n)
      : obs(n * kObsDim),
        lam(n * kLamDim),
        rew(n),
        fobs(n * kObsDim),
        flam(n * kLamDim),
        term(n),
        trunc(n) {}
  StepOutputs out() {
    return {obs.data(),   lam.data(),  rew.data(), term.data(),
            trunc.data(), fobs.data(), flam.data()};
  }
};

FlightEnvOptions options(int n, int threads, uint64_t seed = 3) {
  FlightEnvOptions o;
  o.num_envs = n;
  o.threads = threads;
  o.episodes.seed = seed;
  o.primitives = table();
  return o;
}

EnvConfig quiet_config() {
  EnvConfig c;
  c.wind.enabled = false;
  c.dryden.enabled = false;
  c.noise.enabled = false;
  c.delta_c.enabled = false;
  c.delay.enabled = false;
  c.path.start_offset_m = 0;
  c.path.start_offset_z_m = 0;
  c.path.start_heading_offset_rad = 0;
  c.scenario.p_nominal = 1.0;
  c.scenario.p_stuck_start = c.scenario.p_stuck_onset = 0.0;
  return c;
}

/// A quiet environment of n rows and episodes of `episode_s`, reset, capturing final snapshots.
struct QuietRun {
  FlightVecEnv env;
  Buffers b;
  QuietRun(double episode_s, int n)
      : env(
            [&] {
              EnvConfig c = quiet_config();
              c.episode_s = episode_s;
              return c;
            }(),
            aircraft(), options(n, 1)),
        b(n) {
    env.set_capture_final(true);
    env.reset(b.out());
  }
};

/// Steps `env` (n rows, fresh from reset) until n episodes have ended: act(step, actions) fills the
/// step's actions, seen(episode index, snapshot) gets every row after every step (a row that ended
/// its final snapshot). Returns the ended episodes.
template <class Act, class Seen>
std::vector<EpisodeInfo> fly_until_ended(FlightVecEnv& env, Buffers& b, int n, Act act, Seen seen) {
  std::vector<float> a(static_cast<std::size_t>(n) * kActDim, 0.0f);
  std::vector<EpisodeInfo> done;
  for (int step = 0; done.size() < static_cast<std::size_t>(n); ++step) {
    std::vector<int64_t> index(n);
    for (int r = 0; r < n; ++r) index[r] = env.episode_index(r);
    act(step, a.data());
    env.step(a.data(), b.out());
    for (int r = 0; r < n; ++r)
      seen(index[r], (b.term[r] || b.trunc[r]) ? env.final_snapshot(r) : env.snapshot(r));
    for (const EpisodeInfo& e : env.take_finished()) done.push_back(e);
  }
  return done;
}

}  // namespace

TEST_CASE("Control margin is 1 at trim and 0 at saturation", "[unit]") {
  CHECK(control_margin(0.1, 0.1, -0.4, 0.4) == 1.0);
  CHECK(control_margin(0.4, 0.1, -0.4, 0.4) == 0.0);
  CHECK(control_margin(-0.4, 0.1, -0.4, 0.4) == 0.0);
  CHECK(control_margin(0.25, 0.1, -0.4, 0.4) == Approx(0.5));
  // the throttle's lower limit is 0
  CHECK(control_margin(0.0, 96.0, 0.0, 150.0) == 0.0);
  CHECK(control_margin(48.0, 96.0, 0.0, 150.0) == Approx(0.5));
}

TEST_CASE("The observed control margins are control_margin() of the applied commands", "[unit]") {
  EnvConfig c = quiet_config();
  c.noise.enabled = true;  // margins are not measured: noise must not touch them
  const int n = 8;
  FlightVecEnv env(c, aircraft(), options(n, 1));
  Buffers b(n);
  env.reset(b.out());
  const sim::AircraftParams& p = aircraft().p;
  // the throttle is limited to the propeller fit's valid band [n_valid_min, n_max] (40–150 rev/s)
  REQUIRE(p.n_valid_min == 40.0);
  // the elevator's nose-up travel ends at its stop: the δE whose static C_m trims 0.8 α_stall
  const double alpha_stop = 0.8 * sim::stall_point(aircraft()).alpha;
  REQUIRE(EnvConfig{}.elevator_stop_alpha == 0.8);
  const double lo[4] = {-(p.Cm_0 + p.Cm_alpha * alpha_stop) / p.Cm_dE, -p.dA_max, -p.dR_max,
                        p.n_valid_min};
  REQUIRE(lo[0] > -p.dE_max);
  const double hi[4] = {p.dE_max, p.dA_max, p.dR_max, p.n_max};
  Rng rng(11, 0);
  std::vector<float> act(n * kActDim);
  for (int k = 0; k < 20; ++k) {
    std::vector<RowSnapshot> before;
    for (int r = 0; r < n; ++r) before.push_back(env.snapshot(r));
    for (float& a : act) a = static_cast<float>(rng.uniform(-1.5, 1.5));
    env.step(act.data(), b.out());
    for (int r = 0; r < n; ++r) {
      const RowSnapshot s = env.snapshot(r);
      REQUIRE(s.step == before[r].step + 1);
      for (int j = 0; j < 4; ++j) {
        const double m = control_margin(s.cmd[j], before[r].cmd_ref[j], lo[j], hi[j]);
        CHECK(s.obs[kObsMarginE + j] == static_cast<float>(m));
        CHECK(s.cmd[j] >= lo[j]);
        CHECK(s.cmd[j] <= hi[j]);
      }
    }
  }
  CHECK(std::isnan(control_margin(std::nan(""), 0.1, -0.4, 0.4)));
}

TEST_CASE("PathErrorStats: MPE and MaxPE of a hand-computed path-error series", "[unit]") {
  PathErrorStats s;
  CHECK(s.mean() == 0.0);
  for (double e : {1.0, 4.0, 2.5, 0.5}) s.add(e);
  CHECK(s.mean() == Approx(2.0).epsilon(1e-15));
  CHECK(s.max() == 4.0);
  CHECK(s.count() == 4);
}

TEST_CASE("An episode's MPE and MaxPE are the PathErrorStats of its path errors", "[unit]") {
  const int n = 3;
  QuietRun q(1.0, n);
  FlightVecEnv& env = q.env;
  Buffers& b = q.b;
  std::map<int64_t, PathErrorStats> stats;  // by episode index
  const std::vector<EpisodeInfo> done = fly_until_ended(
      env, b, n, [&](int, float* a) { std::fill(a, a + n * kActDim, 0.1f); },
      [&](int64_t episode, const RowSnapshot& s) { stats[episode].add(s.path_error); });
  for (const EpisodeInfo& e : done) {
    const PathErrorStats& s = stats.at(e.index);
    CHECK(e.length == s.count());
    CHECK(e.mpe == s.mean());
    CHECK(e.maxpe == s.max());
    CHECK(e.maxpe > 0.0);
  }
}

TEST_CASE(
    "The elevator stop: the command ends there, and a stop inside the paths' trims is refused",
    "[unit]") {
  EnvConfig c = quiet_config();
  const sim::AircraftParams& p = aircraft().p;
  const double stop = sim::elevator_trimming(aircraft(), 0.8 * sim::stall_point(aircraft()).alpha);
  CHECK(stop == Approx(-(p.Cm_0 + p.Cm_alpha * 0.8 * 0.2304) / p.Cm_dE).epsilon(1e-3));
  CHECK(stop == Approx(-0.148).margin(0.002));  // −8.5°: docs/model.md §2
  for (const double f : {0.0, 0.8}) {
    c.elevator_stop_alpha = f;
    FlightVecEnv env(c, aircraft(), options(1, 1));
    Buffers b(1);
    env.reset(b.out());
    std::vector<float> act(kActDim, 0.0f);
    act[0] = -1.0f;  // full nose-up
    env.step(act.data(), b.out());
    CHECK(env.snapshot(0).cmd[0] == (f > 0 ? stop : -p.dE_max));
  }
  c.elevator_stop_alpha = 0.05;  // trims α = 0.0115 rad: short of a turn's trim elevator
  CHECK_THROWS_WITH(FlightVecEnv(c, aircraft(), options(1, 1)),
                    Catch::Contains("env.elevator_stop_alpha 0.05") &&
                        Catch::Contains("not beyond the paths' trim elevator"));
}

TEST_CASE("Command smoothness of a sampled sinusoid: closed-form rate RMS and high-pass share",
          "[unit]") {
  // u_k = A sin(2π f k T + φ): u_k − u_{k−1} = 2A sin(π f T) cos(·), whose RMS over whole periods
  // is √2 A sin(π f T); the bilinear Butterworth high-pass passes |H|² = 1 / (1 + (tan(π f_c T) /
  // tan(π f T))⁴) of a sinusoid's power (the analogue Ω⁴ / (Ω⁴ + Ω_c⁴) at Ω = (2/T) tan(ωT/2))
  const double T = 0.04, A = 0.07, phi = 0.3;
  const HighPass hp(T, kSmoothnessCutoffHz);
  for (const double f : {0.5, 1.0, 2.0, 5.0, 11.0}) {
    CommandSmoothness c;
    const int n = 25000;  // whole periods of every f above (1000 s)
    for (int k = 0; k < n; ++k) c.add(A * std::sin(2 * M_PI * f * k * T + phi), hp);
    const double share =
        1.0 /
        (1.0 + std::pow(std::tan(M_PI * kSmoothnessCutoffHz * T) / std::tan(M_PI * f * T), 4));
    INFO("f = " << f << " Hz, closed-form share " << share);
    CHECK(c.rate_rms(T) == Approx(std::sqrt(2.0) * A * std::sin(M_PI * f * T) / T).epsilon(1e-3));
    CHECK(c.hf_share() == Approx(share).epsilon(0.01).margin(2e-4));
  }
  {  // at the cutoff itself half the power passes (the prewarping's point)
    CommandSmoothness c;
    for (int k = 0; k < 25000; ++k) c.add(A * std::sin(2 * M_PI * kSmoothnessCutoffHz * k * T), hp);
    CHECK(c.hf_share() == Approx(0.5).epsilon(0.01));
  }
  CommandSmoothness still;
  for (int k = 0; k < 100; ++k) still.add(-0.05, hp);
  CHECK(still.hf_share() == 0.0);
  CHECK(still.rate_rms(T) == 0.0);
  CHECK(std::isnan(CommandSmoothness{}.hf_share()));
}

TEST_CASE("An episode's smoothness columns are those of its applied surface commands", "[unit]") {
  const int n = 2;
  QuietRun q(4.0, n);
  FlightVecEnv& env = q.env;
  Buffers& b = q.b;
  const EnvConfig& c = env.config();
  std::map<int64_t, std::vector<sim::Command>> cmds;  // by episode index
  Rng rng(11, 0);
  // the elevator alternates (all of it rough), the aileron is smooth, the rudder random
  const auto act = [&](int step, float* a) {
    for (int r = 0; r < n; ++r) {
      a[r * kActDim + 0] = (step % 2 ? 0.1f : -0.1f);
      a[r * kActDim + 1] = static_cast<float>(0.3 * std::sin(0.05 * step));
      a[r * kActDim + 2] = static_cast<float>(0.2 * rng.normal());
      a[r * kActDim + 3] = 0.0f;
    }
  };
  const std::vector<EpisodeInfo> done = fly_until_ended(
      env, b, n, act,
      [&](int64_t episode, const RowSnapshot& s) { cmds[episode].push_back(s.cmd); });
  for (const EpisodeInfo& e : done) {
    const std::vector<sim::Command>& u = cmds.at(e.index);
    REQUIRE(u.size() == static_cast<std::size_t>(e.length));
    const double got_rate[3] = {e.rate_rms_e, e.rate_rms_a, e.rate_rms_r};
    const double got_hf[3] = {e.hf_share_e, e.hf_share_a, e.hf_share_r};
    for (int j = 0; j < 3; ++j) {
      double ss = 0;
      CommandSmoothness cs;
      for (std::size_t k = 0; k < u.size(); ++k) {
        if (k > 0) ss += (u[k][j] - u[k - 1][j]) * (u[k][j] - u[k - 1][j]);
        cs.add(u[k][j], HighPass(c.dt, kSmoothnessCutoffHz));
      }
      INFO("surface " << j);
      CHECK(got_rate[j] == Approx(std::sqrt(ss / (u.size() - 1.0)) / c.dt).epsilon(1e-12));
      CHECK(got_hf[j] == Approx(cs.hf_share()).epsilon(1e-12));
    }
    CHECK(e.hf_share_e > 0.9);   // a Nyquist-rate alternation
    CHECK(e.hf_share_a < 0.05);  // a 0.3 Hz sweep
  }
}

TEST_CASE("Observation layout at a known state (trim on the path, no disturbances)", "[unit]") {
  EnvConfig c = quiet_config();
  FlightVecEnv env(c, aircraft(), options(8, 1));
  Buffers b(8);
  env.reset(b.out());
  const sim::TrimResult& t = (*table())[table()->straight()].trim;
  const auto& p = aircraft().p;
  for (int r = 0; r < 8; ++r) {
    const float* o = b.obs.data() + r * kObsDim;
    const RowSnapshot s = env.snapshot(r);
    // tracking errors vanish at trim on the path (ψ_ref = χ_ref − (χ−ψ)_trim)
    for (int j = kObsP; j <= kObsFz; ++j) CHECK(std::fabs(o[j]) < 1e-6);
    CHECK(o[kObsRefE] == Approx(t.cmd[0] / p.dE_max).margin(1e-6));
    CHECK(o[kObsRefA] == Approx(t.cmd[1] / p.dA_max).margin(1e-6));
    CHECK(o[kObsRefR] == Approx(t.cmd[2] / p.dR_max).margin(1e-6));
    CHECK(o[kObsRefN] == Approx(t.cmd[3] / p.n_max).margin(1e-6));
    for (int j = 0; j < 4; ++j) {
      CHECK(o[kObsPrevE + j] == o[kObsRefE + j]);
      CHECK(o[kObsMarginE + j] == 1.0f);
    }
    CHECK(o[kObsKappa] == 0.0f);
    CHECK(o[kObsGamma] == 0.0f);
    for (int j = kObsXn; j <= kObsZn; ++j) CHECK(std::fabs(o[j]) < 1e-6);
    CHECK(o[kObsSinChi] == Approx(std::sin(s.chi_ref)).margin(1e-5));
    CHECK(o[kObsCosChi] == Approx(std::cos(s.chi_ref)).margin(1e-5));
    CHECK(o[kObsSinChiErr] == Approx(0.0).margin(1e-5));
    CHECK(o[kObsCosChiErr] == Approx(1.0).margin(1e-6));
    for (int j = 0; j < kLamDim; ++j) CHECK(b.lam[r * kLamDim + j] == 0.0f);
  }
}

TEST_CASE("Reward at a perfect trim equals its maximum plus the barrier term", "[unit]") {
  EnvConfig c = quiet_config();
  // at V_nom the stall margin is 1: its term is k_V log(1 + eps)
  c.reward.stall_margin_weight = 0.1;
  FlightVecEnv env(c, aircraft(), options(8, 1));
  Buffers b(8);
  env.reset(b.out());
  std::vector<float> act(8 * kActDim, 0.0f);
  env.step(act.data(), b.out());
  double kmax = 0;
  for (double k1 : c.reward.k1) kmax += k1;
  const double barrier =
      (4 * c.reward.k3 + c.reward.stall_margin_weight) * std::log(1.0 + c.reward.margin_eps);
  for (int r = 0; r < 8; ++r) CHECK(b.rew[r] == Approx(kmax + barrier).margin(1e-5));
}

TEST_CASE("Every observation lies in [-1, 1] under random actions", "[property]") {
  EnvConfig c;
  FlightVecEnv env(c, aircraft(), options(64, 2));
  Buffers b(64);
  env.reset(b.out());
  Rng r(1, 1);
  std::vector<float> act(64 * kActDim);
  int ended = 0;
  for (int k = 0; k < 400; ++k) {
    for (auto& a : act) a = static_cast<float>(3.0 * r.normal());
    env.step(act.data(), b.out());
    for (float v : b.obs) REQUIRE((v >= -1.0f && v <= 1.0f));
    for (float v : b.rew) REQUIRE(std::isfinite(v));
    for (int i = 0; i < 64; ++i)
      if (b.term[i] || b.trunc[i]) {
        ++ended;
        for (int j = 0; j < kObsDim; ++j) REQUIRE(std::fabs(b.fobs[i * kObsDim + j]) <= 1.0f);
      }
  }
  CHECK(ended > 0);
}

TEST_CASE("Training mixture frequencies and actuator / lambda draws", "[property]") {
  ScenarioConfig c;
  Rng r(4, 0);
  std::map<Scenario, int> kinds;
  std::map<int, int> acts;
  std::map<double, int> lams;
  const int n = 30000;
  for (int k = 0; k < n; ++k) {
    const ScenarioSpec s = draw_scenario(c, Protocol::kTrain, 1500, 0.04, r);
    ++kinds[s.scenario];
    if (s.scenario != Scenario::kNominal) {
      ++acts[s.actuator];
      ++lams[s.lam_bar];
      if (s.scenario == Scenario::kStuckStart)
        CHECK(s.onset_step == 0);
      else
        CHECK((s.onset_step >= 1 && s.onset_step <= 1050));
    }
  }
  CHECK(kinds[Scenario::kNominal] / double(n) == Approx(0.2).margin(0.01));
  CHECK(kinds[Scenario::kStuckStart] / double(n) == Approx(0.4).margin(0.01));
  CHECK(kinds[Scenario::kStuckOnset] / double(n) == Approx(0.4).margin(0.01));
  CHECK(kinds[Scenario::kFlutter] == 0);
  const int failed = n - kinds[Scenario::kNominal];
  for (int a = 0; a < 3; ++a) CHECK(acts[a] / double(failed) == Approx(1.0 / 3).margin(0.015));
  REQUIRE(lams.size() == 5);
  for (auto& kv : lams) CHECK(kv.second / double(failed) == Approx(0.2).margin(0.015));
}

TEST_CASE("Flutter generator: duration, hold times and bounds", "[property]") {
  ScenarioConfig c;
  Rng r(8, 0);
  const double dt = 0.04;
  for (int k = 0; k < 2000; ++k) {
    const ScenarioSpec s = draw_scenario(c, Protocol::kFlutter, 1500, dt, r);
    REQUIRE(s.scenario == Scenario::kFlutter);
    const double dur = (s.end_step - s.onset_step) * dt;
    CHECK((dur >= 1.0 - 1e-9 && dur <= 10.0 + 1e-9));
    CHECK((s.onset_step >= 1 && s.onset_step <= 1050));
    REQUIRE(s.holds >= 1);
    CHECK(s.hold_start[0] == s.onset_step);
    for (int h = 0; h < s.holds; ++h) {
      const int64_t end = h + 1 < s.holds ? s.hold_start[h + 1] : s.end_step;
      const double hold = (end - s.hold_start[h]) * dt;
      if (h + 1 < s.holds)
        CHECK((hold >= 0.2 - 1e-9 && hold <= 1.0 + 1e-9));
      else
        CHECK(hold <= 1.0 + 1e-9);  // the last hold is cut at the flutter end
      CHECK(std::fabs(s.hold_value[h] - s.lam_bar) <= 0.2 + 1e-12);
    }
    // λ follows the holds and is nominal outside the window
    int32_t cur = 0;
    double lam[6];
    lambda_at(s, s.onset_step - 1, &cur, lam);
    CHECK(lam[2 * s.actuator] == 0.0);
    lambda_at(s, s.onset_step, &cur, lam);
    CHECK(lam[2 * s.actuator] == 1.0);
    CHECK(lam[2 * s.actuator + 1] == s.hold_value[0]);
    lambda_at(s, s.end_step, &cur, lam);
    CHECK(lam[2 * s.actuator] == 0.0);
  }
}

TEST_CASE("Results are identical across thread counts", "[property]") {
  EnvConfig c;
  const int n = 100;
  FlightVecEnv e1(c, aircraft(), options(n, 1));
  FlightVecEnv e2(c, aircraft(), options(n, 2));
  Buffers b1(n), b2(n);
  e1.reset(b1.out());
  e2.reset(b2.out());
  Rng r(2, 2);
  std::vector<float> act(n * kActDim);
  for (int k = 0; k < 300; ++k) {
    for (auto& a : act) a = static_cast<float>(r.uniform(-1, 1));
    e1.step(act.data(), b1.out());
    e2.step(act.data(), b2.out());
    REQUIRE(b1.obs == b2.obs);
    REQUIRE(b1.rew == b2.rew);
    REQUIRE(b1.term == b2.term);
    REQUIRE(b1.lam == b2.lam);
  }
  const auto f1 = e1.take_finished(), f2 = e2.take_finished();
  REQUIRE(f1.size() == f2.size());
  for (std::size_t i = 0; i < f1.size(); ++i) {
    CHECK(f1[i].index == f2[i].index);
    CHECK(f1[i].maxpe == f2[i].maxpe);
  }
}

TEST_CASE("A flutter observed at its centre: λ_val frozen at λ̄, the flight unchanged",
          "[property]") {
  EnvConfig c;
  c.mode = "eval";
  const int n = 16;
  FlightEnvOptions o = options(n, 1);
  o.episodes = c.eval_set(Protocol::kFlutter, n);
  EnvConfig cc = c;
  cc.scenario.flutter.observed = "centre";
  FlightVecEnv shown(c, aircraft(), o), centre(cc, aircraft(), o);
  Buffers b1(n), b2(n);
  shown.reset(b1.out());
  centre.reset(b2.out());
  const std::vector<float> zero(n * kActDim, 0.0f);
  std::vector<float> frozen(n, NAN);
  int active = 0, moved = 0;
  for (int k = 0; k < 1400; ++k) {  // every onset (<= 1050) and most flutters' ends
    shown.step(zero.data(), b1.out());
    centre.step(zero.data(), b2.out());
    REQUIRE(b1.obs == b2.obs);  // what the aircraft does does not depend on what λ shows
    for (int i = 0; i < n; ++i)
      for (int f = 0; f < kFailableSurfaces; ++f) {
        const float* l1 = &b1.lam[i * kLamDim];
        const float* l2 = &b2.lam[i * kLamDim];
        REQUIRE(l1[lam_fail(f)] == l2[lam_fail(f)]);
        if (l1[lam_fail(f)] == 0.0f) {
          REQUIRE(l2[lam_val(f)] == 0.0f);
          continue;
        }
        ++active;
        if (std::isnan(frozen[i])) {
          frozen[i] = l2[lam_val(f)];
          // a flutter's centre λ̄ is drawn from Λ_eval
          const auto& set = c.scenario.lambda_eval;
          CHECK(std::any_of(set.begin(), set.end(),
                            [&](double x) { return static_cast<float>(x) == frozen[i]; }));
        }
        REQUIRE(l2[lam_val(f)] == frozen[i]);  // one value through the flutter: its centre
        // the deflection shown jumps within λ̄ ± half-width (clamped to the travel)
        CHECK(std::abs(l1[lam_val(f)] - frozen[i]) <= c.scenario.flutter.half_width + 1e-6);
        moved += l1[lam_val(f)] != frozen[i];
      }
  }
  CHECK(active > 16 * 25);  // every row fluttered, at least a second each
  CHECK(moved > active / 2);
}

TEST_CASE("Disturbance streams are identical under two different action sequences", "[property]") {
  EnvConfig c;
  c.mode = "eval";  // no 25 m termination, so both runs stay in the same episodes
  const int n = 16;
  FlightEnvOptions o = options(n, 1);
  o.episodes = c.eval_set(Protocol::kFlutter, -1);
  FlightVecEnv e1(c, aircraft(), o), e2(c, aircraft(), o);
  Buffers b1(n), b2(n);
  e1.reset(b1.out());
  e2.reset(b2.out());
  Rng r(6, 6);
  std::vector<float> zero(n * kActDim, 0.0f), act(n * kActDim);
  for (int k = 0; k < 200; ++k) {
    // inside the elevator stop (a clipped elevator would bias the run into the ground)
    for (auto& a : act) a = static_cast<float>(r.uniform(-0.25, 0.25));
    e1.step(zero.data(), b1.out());
    e2.step(act.data(), b2.out());
    REQUIRE(b1.lam == b2.lam);
    for (int i = 0; i < n; ++i) {
      const RowSnapshot s1 = e1.snapshot(i), s2 = e2.snapshot(i);
      REQUIRE(s1.episode == s2.episode);
      REQUIRE(s1.gust_body == s2.gust_body);
      REQUIRE(s1.delta_C == s2.delta_C);
      REQUIRE(s1.wind_steady == s2.wind_steady);
      REQUIRE(s1.delay == s2.delay);
    }
  }
  for (int i = 0; i < n; ++i) {
    const Path &p1 = e1.path(i), &p2 = e2.path(i);
    REQUIRE(p1.count == p2.count);
    for (int s = 0; s < p1.count; ++s) CHECK(p1.seg[s].chi0_rad == p2.seg[s].chi0_rad);
  }
}

TEST_CASE("The virtual vehicle regulates the along-track error", "[property]") {
  EnvConfig c = quiet_config();
  const std::string law = GENERATE(as<std::string>{}, "blend", "clock", "progress", "airspeed");
  INFO("law " << law);
  c.experimental.virtual_vehicle.law = law;
  c.path.start_offset_m = 5.0;
  c.path.straight_min_s = 8.0;  // stay on the first straight
  FlightVecEnv env(c, aircraft(), options(16, 1));
  Buffers b(16);
  env.reset(b.out());
  std::vector<double> e0(16);
  for (int i = 0; i < 16; ++i) e0[i] = env.snapshot(i).e_along;
  std::vector<float> zero(16 * kActDim, 0.0f);
  const int steps = 75;  // 3 s: |e_along| decays as e^{-k_s t} = 0.22
  for (int k = 0; k < steps; ++k) env.step(zero.data(), b.out());
  for (int i = 0; i < 16; ++i) {
    const double e = env.snapshot(i).e_along;
    INFO("row " << i << ": e_along " << e0[i] << " -> " << e);
    CHECK(std::fabs(e) <= 0.3 * std::fabs(e0[i]) + 0.05);
  }
}

TEST_CASE("A steady tailwind leaves the lag of docs/model.md §4 under each virtual-vehicle law",
          "[property]") {
  // trim flight with zero actions in a steady wind keeps its airspeed, so the aircraft's speed
  // along the path is V + t̂ᵀw and d e_along/dt = (1 − w_p) t̂ᵀw − k_s e_along (clock, blend,
  // progress) or −k_s e_along (airspeed: the reference moves at V through the air mass)
  EnvConfig c = quiet_config();
  c.mode = "eval";  // no 25 m stop: the crosswind part drifts the open-loop aircraft off the line
  c.wind.enabled = true;
  c.wind.speed_min_mps = c.wind.speed_max_mps = 4.0;
  c.path.straight_min_s = c.path.straight_max_s = 12.0;  // stay on the first straight
  struct Law {
    const char* name;
    double w_p;  // weight of the aircraft's progress
    bool air;    // the airspeed law
  };
  for (const Law& l : {Law{"clock", 0.0, false}, Law{"blend", 0.5, false},
                       Law{"progress", 1.0, false}, Law{"airspeed", 1.0, true}}) {
    INFO("law " << l.name);
    c.experimental.virtual_vehicle.law = l.name;
    const int n = 8;
    FlightVecEnv env(c, aircraft(), options(n, 1));
    Buffers b(n);
    env.reset(b.out());
    std::vector<float> zero(n * kActDim, 0.0f);
    for (int k = 0; k < 250; ++k) env.step(zero.data(), b.out());  // 10 s = 5 / k_s
    for (int i = 0; i < n; ++i) {
      const RowSnapshot s = env.snapshot(i);
      REQUIRE(s.segment == 0);
      REQUIRE(s.step == 250);  // still the first episode
      const double chi = env.path(i).seg[0].chi0_rad;
      const double tw = std::cos(chi) * s.wind_steady[0] + std::sin(chi) * s.wind_steady[1];
      const double want = l.air ? 0.0 : (1.0 - l.w_p) * tw / c.virtual_vehicle.k_s;
      INFO("row " << i << ": tailwind " << tw << " m/s, e_along " << s.e_along << ", want "
                  << want);
      CHECK(s.airspeed == Approx(c.path.airspeed_mps).margin(0.05));
      CHECK(s.e_along == Approx(want).margin(0.1));
    }
  }
}

TEST_CASE("Ground contact ends the episode; departures are flagged", "[property]") {
  EnvConfig c = quiet_config();
  c.mode = "eval";
  c.path.altitude_m = 4.0;  // start 4 m above the ground
  const int n = 4;
  std::vector<float> dive(n * kActDim, 0.0f);
  for (int i = 0; i < n; ++i) dive[i * kActDim + 0] = 1.0f;  // full down elevator (δE > 0)
  SECTION("ground on: cause ground, terminated, MaxPE up to the impact") {
    FlightVecEnv env(c, aircraft(), options(n, 1));
    Buffers b(n);
    env.reset(b.out());
    int ended = 0;
    for (int k = 0; k < 200 && ended < n; ++k) {
      env.step(dive.data(), b.out());
      for (int i = 0; i < n; ++i)
        if (b.term[i]) ++ended;
    }
    const auto fin = env.take_finished();
    REQUIRE(fin.size() == static_cast<std::size_t>(n));
    for (const auto& f : fin) {
      CHECK(f.cause == "ground");
      CHECK(f.length < 200);
      CHECK(f.maxpe >= 3.0);  // it left the path by at least its height
      CHECK(f.maxpe < 30.0);
      CHECK(f.max_vertical >= 3.0);
    }
  }
  SECTION("ground off: the episode flies on below altitude 0") {
    c.termination.ground = false;
    FlightVecEnv env(c, aircraft(), options(n, 1));
    Buffers b(n);
    env.reset(b.out());
    for (int k = 0; k < 150; ++k) env.step(dive.data(), b.out());
    CHECK(env.take_finished().empty());
    CHECK(env.snapshot(0).x[sim::kPd] > 0.0);
  }
  SECTION("trim flight does not depart; a full-up stall does") {
    c.path.altitude_m = 100.0;
    c.episode_s = 8.0;
    c.path.straight_min_s = c.path.straight_max_s = 12.0;  // level flight on the first straight
    std::vector<float> zero(n * kActDim, 0.0f), stall(n * kActDim, 0.0f);
    for (int i = 0; i < n; ++i) {
      stall[i * kActDim + 0] = -1.0f;  // full up elevator
      stall[i * kActDim + 3] = -1.0f;  // throttle to the bottom of its band
    }
    const sim::StallPoint sp = sim::stall_point(aircraft());
    for (bool up : {false, true}) {
      FlightVecEnv env(c, aircraft(), options(n, 1));
      Buffers b(n);
      env.reset(b.out());
      for (int k = 0; k < 200; ++k) env.step(up ? stall.data() : zero.data(), b.out());
      const auto fin = env.take_finished();
      REQUIRE(fin.size() == static_cast<std::size_t>(n));
      for (const auto& f : fin) {
        INFO((up ? "stall" : "trim")
             << ": max α " << f.max_alpha << ", min V_r " << f.min_airspeed);
        CHECK(f.departed == (up ? 1 : 0));
        if (up)
          CHECK((f.max_alpha > sp.alpha || f.min_airspeed < sp.V_stall));
        else
          CHECK(f.min_airspeed == Approx(21.0).margin(0.5));
        // the level trim's 96.2 rev/s less the throttle scale of 55 rev/s (inside [40, 150])
        CHECK(f.min_throttle == Approx(up ? -55.0 : 0.0).margin(1e-9));
      }
    }
  }
}

namespace {
// The airframe with every moment of inertia J (kg m²) and no product of inertia.
sim::Aircraft with_inertia(double J) {
  sim::Aircraft a = aircraft();
  a.p.Jxx = a.p.Jyy = a.p.Jzz = J;
  a.p.Jxz = 0.0;
  return sim::Aircraft(a.p);
}
// Resets `env`, then `steps` steps of uniform random actions in [-1, 1]; `after` runs after each.
template <class F>
void fly_random(FlightVecEnv& env, Buffers& b, int steps, F after) {
  env.reset(b.out());
  Rng r(3, 3);
  std::vector<float> act(b.obs.size() / kObsDim * kActDim);
  for (int k = 0; k < steps; ++k) {
    for (auto& a : act) a = static_cast<float>(r.uniform(-1, 1));
    env.step(act.data(), b.out());
    after();
  }
}
}  // namespace

TEST_CASE("A diverging aircraft is terminated, counted and never produces NaN", "[property]") {
  EnvConfig c;
  c.termination.rate_max_rad_s = 1e300;  // no `bounds` stop: let the state reach NaN
  const int n = 16;
  FlightVecEnv env(c, with_inertia(1e-7), options(n, 1));  // absurd: RK4 blows up within steps
  Buffers b(n);
  fly_random(env, b, 100, [&] {
    for (float v : b.obs) REQUIRE(std::isfinite(v));
    for (float v : b.fobs) REQUIRE(std::isfinite(v));
    for (float v : b.rew) REQUIRE(std::isfinite(v));
  });
  const auto fin = env.take_finished();
  int nonfinite = 0;
  for (const auto& f : fin) {
    nonfinite += f.cause == "nonfinite";
    // its finite steps' path errors; with none (NaN on its first step) there is no score, not 0
    if (f.cause == "nonfinite" && f.length == 1) {
      CHECK(std::isnan(f.mpe));
      CHECK(std::isnan(f.maxpe));
    } else {
      CHECK(std::isfinite(f.mpe));
    }
    CHECK(std::isfinite(f.ep_return));
    // validation ranks a diverged episode below every flown one, whatever its finite-step MaxPE
    const bool diverged = f.cause == "nonfinite" || f.cause == "airspeed";
    CHECK(is_divergence(f.cause) == diverged);
    CHECK(env.score(f) == (diverged ? -HUGE_VAL : -f.maxpe));
  }
  CHECK(nonfinite > 0);
  CHECK(env.nonfinite_resets() == nonfinite);
}

TEST_CASE("An absurd finite state is a divergence (cause bounds), caught before NaN",
          "[property]") {
  const int n = 16;
  SECTION("body rates beyond env.termination.rate_max_rad_s") {
    EnvConfig c;
    // a milder version of the airframe above (1e-2 kg m²): rates grow past any physical value
    // without becoming non-finite within one step (1e-4 and below: mostly non-finite at once)
    FlightVecEnv env(c, with_inertia(1e-2), options(n, 1));
    Buffers b(n);
    fly_random(env, b, 100, [] {});
    const auto fin = env.take_finished();
    REQUIRE(!fin.empty());
    int bounds = 0;
    for (const auto& f : fin) {
      bounds += f.cause == "bounds";
      CHECK(f.cause != "time_limit");
      CHECK(f.cause != "nonfinite");
      if (f.cause == "bounds") {
        CHECK(is_divergence(f.cause));
        CHECK(env.score(f) == -HUGE_VAL);
        CHECK(std::isfinite(f.maxpe));  // a finite state: its path error is scored
      }
    }
    CHECK(bounds > 0);
  }
  SECTION("a path error beyond env.termination.path_error_max_m, in evaluation too") {
    EnvConfig c = quiet_config();
    c.mode = "eval";
    c.termination.path_error_max_m = 1e-6;
    FlightVecEnv env(c, aircraft(), options(n, 1));
    Buffers b(n);
    env.reset(b.out());
    std::vector<float> act(n * kActDim, 0.3f);
    env.step(act.data(), b.out());
    const auto fin = env.take_finished();
    REQUIRE(fin.size() == static_cast<std::size_t>(n));
    for (const auto& f : fin) {
      CHECK(f.cause == "bounds");
      CHECK(f.length == 1);
    }
  }
}

TEST_CASE("Checkpointed state continues bit-exactly", "[property]") {
  EnvConfig c;
  const int n = 24;
  FlightVecEnv e1(c, aircraft(), options(n, 1));
  Buffers b1(n), b2(n);
  e1.reset(b1.out());
  std::vector<float> act(n * kActDim, 0.1f);
  for (int k = 0; k < 50; ++k) e1.step(act.data(), b1.out());
  const std::string st = e1.save_state();
  FlightVecEnv e2(c, aircraft(), options(n, 2));
  e2.load_state(st);
  for (int k = 0; k < 100; ++k) {
    e1.step(act.data(), b1.out());
    e2.step(act.data(), b2.out());
    REQUIRE(b1.obs == b2.obs);
    REQUIRE(b1.rew == b2.rew);
  }
}

TEST_CASE("An env file without an env: section is an error, not the defaults", "[unit]") {
  const std::string file = std::string(HYPERRL_SOURCE_DIR) + "/experiments/mlp.yaml";
  try {
    load_env_config(file, {}, EnvSection::kRequired);
    FAIL("no error for a file without env:");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("no env: section"));
    CHECK_THAT(std::string(e.what()), Catch::Contains("model"));  // the keys it has
  }
  // an experiment file may leave env: out (the defaults); no file is the defaults
  CHECK(load_env_config(file).dt == EnvConfig{}.dt);
  CHECK(load_env_config("", {}, EnvSection::kRequired).dt == EnvConfig{}.dt);
}

TEST_CASE("A damaged env state is refused, never loaded", "[property]") {
  EnvConfig c;
  const int n = 4;
  FlightVecEnv e1(c, aircraft(), options(n, 1));
  Buffers b(n);
  e1.reset(b.out());
  std::vector<float> act(n * kActDim, 0.1f);
  for (int k = 0; k < 5; ++k) e1.step(act.data(), b.out());
  const std::string st = e1.save_state();
  FlightVecEnv e2(c, aircraft(), options(n, 1));
  // a flipped bit anywhere past the header (the episode set, a row array, the simulator state,
  // the checksum itself) is a CheckpointError naming the damage
  for (const std::size_t at :
       {std::size_t{40}, st.size() / 3, st.size() / 2, st.size() - 20, st.size() - 2}) {
    std::string bad = st;
    bad[at] = static_cast<char>(bad[at] ^ 0x04);
    CHECK_THROWS_WITH(e2.load_state(bad), Catch::Contains("damaged"));
  }
  CHECK_THROWS_WITH(e2.load_state(st.substr(0, st.size() - 1)), Catch::Contains("damaged"));
  CHECK_NOTHROW(e2.load_state(st));
}

TEST_CASE("reset_rows starts the next episode of its rows only", "[episodes]") {
  EnvConfig c;
  const int n = 4;
  FlightVecEnv env(c, aircraft(), options(n, 1));
  Buffers b(n);
  env.reset(b.out());
  std::vector<float> act(n * kActDim, 0.05f);
  for (int k = 0; k < 10; ++k) env.step(act.data(), b.out());
  const std::vector<float> before = b.obs;
  const uint8_t mask[n] = {0, 0, 1, 0};
  env.reset_rows(mask, b.out());
  CHECK(env.episode_index(2) == 2 + n);  // row 2's next episode of first + r + jN
  CHECK(env.episode_index(1) == 1);
  CHECK(env.next_unstarted() == 2 + n + 1);
  for (int r : {0, 1, 3})
    CHECK(std::equal(b.obs.begin() + r * kObsDim, b.obs.begin() + (r + 1) * kObsDim,
                     before.begin() + r * kObsDim));
  // row 2 now flies episode 6 from its start: the first observation of a fresh env's episode 6
  FlightEnvOptions o = options(1, 1);
  o.episodes = EpisodeSet{Protocol::kTrain, o.episodes.seed, 2 + n, -1};
  FlightVecEnv fresh(c, aircraft(), o);
  Buffers f(1);
  fresh.reset(f.out());
  CHECK(std::equal(f.obs.begin(), f.obs.end(), b.obs.begin() + 2 * kObsDim));
}

TEST_CASE("Rows of an exhausted evaluation set write zeros", "[episodes]") {
  EnvConfig c;
  c.mode = "eval";
  c.episode_s = 1.0;
  FlightEnvOptions o = options(3, 1);
  o.episodes = c.eval_set(Protocol::kNominal, 2);
  FlightVecEnv env(c, aircraft(), o);
  Buffers b(3);
  env.reset(b.out());
  CHECK_FALSE(env.row_active(2));
  std::vector<float> act(3 * kActDim, 0.4f);
  for (int k = 0; k < 30; ++k) {
    env.step(act.data(), b.out());
    for (int j = 0; j < kObsDim; ++j) REQUIRE(b.obs[2 * kObsDim + j] == 0.0f);
    for (int j = 0; j < kLamDim; ++j) REQUIRE(b.lam[2 * kLamDim + j] == 0.0f);
  }
  CHECK(env.all_done());
  CHECK(std::all_of(b.obs.begin(), b.obs.end(), [](float x) { return x == 0.0f; }));
}

namespace {
/// The first observation and λ of every episode of `set` (one row per episode): a fingerprint that
/// two different episodes share only by accident.
std::vector<std::vector<float>> first_observations(const EnvConfig& c, const EpisodeSet& set) {
  FlightEnvOptions o = options(static_cast<int>(set.count), 2);
  o.episodes = set;
  FlightVecEnv env(c, aircraft(), o);
  Buffers b(static_cast<int>(set.count));
  env.reset(b.out());
  std::vector<std::vector<float>> rows;
  for (int64_t i = 0; i < set.count; ++i) {
    std::vector<float> r(b.obs.begin() + i * kObsDim, b.obs.begin() + (i + 1) * kObsDim);
    r.insert(r.end(), b.lam.begin() + i * kLamDim, b.lam.begin() + (i + 1) * kLamDim);
    rows.push_back(std::move(r));
  }
  return rows;
}
}  // namespace

TEST_CASE("The episode seed keys the episodes of an evaluation set", "[episodes]") {
  EnvConfig c;
  c.mode = "eval";
  for (Protocol p : {Protocol::kStatic, Protocol::kFlutter, Protocol::kNominal}) {
    const EpisodeSet a = c.eval_set(p, 16);
    EpisodeSet b = a;
    b.seed = a.seed + 1;
    const auto oa = first_observations(c, a), oa2 = first_observations(c, a),
               ob = first_observations(c, b);
    CHECK(oa == oa2);  // the same set is the same episodes
    for (std::size_t i = 0; i < oa.size(); ++i)
      CHECK(oa[i] != ob[i]);  // another seed: other episodes
  }
  // the set's first index: episode k of [k, k+1) is episode k of [0, n)
  const auto all = first_observations(c, c.eval_set(Protocol::kStatic, 8));
  const auto one = first_observations(c, c.eval_set(Protocol::kStatic, 1, 5));
  CHECK(one[0] == all[5]);
  CHECK_THROWS_AS(c.eval_set(Protocol::kTrain, 4), Error);
}

TEST_CASE("A saved env state keeps its episode set", "[episodes]") {
  EnvConfig c;
  c.mode = "eval";
  FlightEnvOptions o = options(4, 1);
  o.episodes = EpisodeSet{Protocol::kFlutter, 77, 10, 8};
  FlightVecEnv e1(c, aircraft(), o);
  Buffers b(4);
  e1.reset(b.out());
  FlightVecEnv e2(c, aircraft(), options(4, 1));
  e2.load_state(e1.save_state());
  CHECK(e2.episodes().protocol == Protocol::kFlutter);
  CHECK(e2.episodes().seed == 77);
  CHECK(e2.episodes().first == 10);
  CHECK(e2.episodes().count == 8);
}

TEST_CASE("The alpha limiter pushes the elevator nose-down above its limit, and only there",
          "[unit]") {
  // Rows start at their first segment's trim; one step with zero actions. References: the same env
  // without the limiter, and the surface lag's RK4 step in closed form. The policy's command
  // (snapshot.cmd, the reward's and the observation's) never changes; the elevator the aircraft
  // receives does, by gain * (alpha - limit).
  const int n = 8;
  auto run = [&](double limit, double gain) {
    EnvConfig c = quiet_config();
    c.experimental.envelope.alpha_limit_rad = limit;
    c.experimental.envelope.alpha_gain = gain;
    FlightVecEnv env(c, aircraft(), options(n, 1));
    Buffers b(n);
    env.reset(b.out());
    std::vector<RowSnapshot> before;
    for (int i = 0; i < n; ++i) before.push_back(env.snapshot(i));
    const std::vector<float> act(n * 4, 0.0f);
    env.step(act.data(), b.out());
    std::vector<std::pair<RowSnapshot, RowSnapshot>> rows;
    for (int i = 0; i < n; ++i) rows.emplace_back(before[i], env.snapshot(i));
    return rows;
  };
  const auto off = run(0.0, 4.0);
  const auto low = run(0.01, 4.0);  // below every trim alpha: acts on every row
  const auto high = run(0.2, 4.0);  // above every trim alpha: acts on none
  for (int i = 0; i < n; ++i) {
    const double a0 = off[i].first.alpha;
    REQUIRE(a0 > 0.01);
    REQUIRE(a0 < 0.2);
    // the policy's command is the same in all three
    CHECK(low[i].second.cmd[0] == off[i].second.cmd[0]);
    CHECK(high[i].second.cmd[0] == off[i].second.cmd[0]);
    // the elevator state after one step with the low limit, against the closed form: the surface
    // lag is linear, so RK4 over dt takes δ to u + (δ0 − u) g with g = 1 − r + r²/2 − r³/6 + r⁴/24,
    // r = dt / τ_s, and the two runs differ by (u_low − u_off)(1 − g), u_low the policy's command
    // plus 4 (α0 − 0.01) clipped to the elevator's limit
    const double r = quiet_config().dt / aircraft().p.tau_surface;
    const double g = 1.0 - r + r * r / 2.0 - r * r * r / 6.0 + r * r * r * r / 24.0;
    const double u_off = off[i].second.cmd[0];
    const double u_low = std::min(u_off + 4.0 * (a0 - 0.01), aircraft().p.dE_max);
    REQUIRE(u_low > u_off);
    CHECK(low[i].second.x[sim::kDE] - off[i].second.x[sim::kDE] ==
          Approx((u_low - u_off) * (1.0 - g)).epsilon(1e-9));
    // the high limit leaves the step bit for bit the same as no limiter
    for (int k = 0; k < sim::kStateSize; ++k) CHECK(high[i].second.x[k] == off[i].second.x[k]);
  }
  // a limit at or above the stall angle is refused with the key's name
  EnvConfig bad = quiet_config();
  bad.experimental.envelope.alpha_limit_rad = 0.3;
  CHECK_THROWS_WITH(FlightVecEnv(bad, aircraft(), options(n, 1)),
                    Catch::Contains("env.experimental.envelope.alpha_limit_rad"));
}

TEST_CASE("train_min_fraction narrows the training episodes' control delay, not the evaluation's",
          "[episodes]") {
  // d = (lo + u (max − lo)) dt with the episode's own uniform u: lo = train_min_fraction in the
  // training stream, 0 in an evaluation set
  const int n = 64;
  auto delays = [&](const EnvConfig& c, const EpisodeSet& set) {
    FlightEnvOptions o = options(n, 1);
    o.episodes = set;
    FlightVecEnv env(c, aircraft(), o);
    Buffers b(n);
    env.reset(b.out());
    std::vector<double> d(n);
    for (int i = 0; i < n; ++i) d[i] = env.snapshot(i).delay;
    return d;
  };
  EnvConfig base, wide;
  base.delay.train_min_fraction = 0.0;  // the paper's U[0, dt]
  wide.delay.train_min_fraction = 0.75;
  const double dt = base.dt;
  const EpisodeSet train{Protocol::kTrain, 3, 0, -1};
  const auto d0 = delays(base, train), d1 = delays(wide, train);
  for (int i = 0; i < n; ++i) {
    const double u = d0[i] / dt;  // the episode's uniform draw (max_fraction 1)
    REQUIRE(u >= 0.0);
    REQUIRE(u <= 1.0);
    CHECK(d1[i] == Approx((0.75 + 0.25 * u) * dt).epsilon(1e-12));
    CHECK(d1[i] >= 0.75 * dt);
  }
  EnvConfig base_eval = base, wide_eval = wide;
  base_eval.mode = wide_eval.mode = "eval";
  const EpisodeSet nominal = base_eval.eval_set(Protocol::kNominal, n);
  CHECK(delays(base_eval, nominal) == delays(wide_eval, nominal));  // evaluation sets unchanged
  // a training minimum above the maximum is a config error, named by key
  const std::string file = std::string(HYPERRL_SOURCE_DIR) + "/configs/env/default.yaml";
  try {
    load_env_config(file, {"env.delay.max_fraction=0.5", "env.delay.train_min_fraction=0.75"});
    FAIL("no error for train_min_fraction > max_fraction");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("env.delay.max_fraction"));
  }
}

TEST_CASE("Upsets: each kind starts where it says, from a stream that leaves the rest unchanged",
          "[episodes]") {
  // every episode of an evaluation set starts in an upset (eval_share 1), the trim state moved
  // as docs/model.md §5 says; with eval_share 0.5 the episodes drawn without one fly exactly as
  // with no upsets at all
  const int n = 300;
  EnvConfig c = quiet_config();
  c.mode = "eval";
  c.upset.eval_share = 1.0;
  const sim::StallPoint sp = sim::stall_point(aircraft());
  const double V = c.path.airspeed_mps, deg = M_PI / 180.0;
  c.episode_s = 0.04;  // one step: the kind is reported when the episode ends
  FlightEnvOptions o = options(n, 1);
  o.episodes = c.eval_set(Protocol::kNominal, n);
  FlightVecEnv env1(c, aircraft(), o);
  Buffers b1(n);
  env1.reset(b1.out());
  std::vector<RowSnapshot> start(n);
  for (int i = 0; i < n; ++i) start[i] = env1.snapshot(i);
  std::vector<float> zero(static_cast<std::size_t>(n) * kActDim, 0.0f);
  env1.step(zero.data(), b1.out());
  const auto fin = env1.take_finished();
  REQUIRE(fin.size() == static_cast<std::size_t>(n));
  int count[4] = {0, 0, 0, 0};
  for (const EpisodeInfo& e : fin) {
    const RowSnapshot& s = start[e.row];
    REQUIRE(s.episode == e.index);
    const int kind = static_cast<int>(e.upset);
    REQUIRE(kind >= 1);
    REQUIRE(kind <= 3);
    ++count[kind];
    INFO("episode " << e.index << " kind " << kind);
    if (kind == 1) {
      CHECK(std::fabs(s.x[sim::kPhi]) >= 60.0 * deg - 1e-12);
      CHECK(std::fabs(s.x[sim::kPhi]) <= 90.0 * deg + 1e-12);
      CHECK(s.airspeed == Approx(V).epsilon(0.02));
    } else if (kind == 2) {
      CHECK(s.x[sim::kTheta] - s.theta_ref >= 20.0 * deg - 1e-12);
      CHECK(s.x[sim::kTheta] - s.theta_ref <= 40.0 * deg + 1e-12);
      CHECK(s.airspeed >= 0.6 * V * 0.98);
      CHECK(s.airspeed <= 0.8 * V * 1.02);
    } else {
      CHECK(s.alpha >= 1.5 * sp.alpha - 1e-9);
      CHECK(s.alpha <= 3.0 * sp.alpha + 1e-9);
      CHECK(s.airspeed >= 0.6 * V * 0.98);
      CHECK(s.airspeed <= 0.8 * V * 1.02);
    }
  }
  for (int k = 1; k <= 3; ++k) {  // equal shares: 100 expected of each, 5 binomial σ ≈ 41
    CHECK(count[k] > 59);
    CHECK(count[k] < 141);
  }

  // the share: about half the episodes; those without an upset are the no-upset episodes exactly
  auto fly = [&](double share) {
    EnvConfig e = quiet_config();
    e.mode = "eval";
    e.wind.enabled = e.dryden.enabled = e.noise.enabled = true;  // every stream in use
    e.episode_s = 4.0;
    e.upset.eval_share = share;
    FlightEnvOptions eo = options(64, 1);
    eo.episodes = e.eval_set(Protocol::kNominal, 64);
    FlightVecEnv ev(e, aircraft(), eo);
    Buffers bb(64);
    ev.reset(bb.out());
    std::vector<float> a(64 * kActDim, 0.0f);
    std::map<int64_t, EpisodeInfo> out;
    while (out.size() < 64) {
      ev.step(a.data(), bb.out());
      for (const EpisodeInfo& f : ev.take_finished()) out[f.index] = f;
    }
    return out;
  };
  const auto none = fly(0.0), half = fly(0.5);
  int upsets = 0;
  for (const auto& [k, e] : half) {
    CHECK(none.at(k).upset == 0);
    if (e.upset != 0) {
      ++upsets;
      continue;
    }
    CHECK(e.mpe == none.at(k).mpe);
    CHECK(e.maxpe == none.at(k).maxpe);
    CHECK(std::isnan(e.recovery_s));
  }
  CHECK(upsets > 16);  // 32 expected
  CHECK(upsets < 48);
}

TEST_CASE("Upsets: training stops at the recovery limit until the aircraft has recovered",
          "[episodes]") {
  // zero actions (the segment's trim command) from every kind of upset; a training episode may
  // pass the 25 m stop only in its recovery phase, and recovery_s is the first step at which α is
  // below stall, V_r ≥ 0.8 V_nom, |φ − φ_ref| ≤ 15° and the path error ≤ 25 m
  const int n = 48;
  EnvConfig c = quiet_config();
  c.upset.share = 1.0;
  c.episode_s = 20.0;
  c.upset.recovery_path_error_m = 60.0;
  FlightEnvOptions o = options(n, 1);
  o.episodes = EpisodeSet{Protocol::kTrain, 11, 0, n};
  FlightVecEnv env(c, aircraft(), o);
  Buffers b(n);
  env.set_capture_final(true);
  env.reset(b.out());
  const sim::StallPoint sp = sim::stall_point(aircraft());
  std::map<int64_t, double> first_ok;  // episode -> first time the recovery conditions held
  int beyond = 0;  // steps flown on with a path error above 25 m before recovering
  std::map<int64_t, RowSnapshot> last;
  auto ok = [&](const RowSnapshot& s) {
    const double dphi = std::remainder(s.x[sim::kPhi] - s.phi_ref, 2.0 * M_PI);
    return s.alpha < sp.alpha && s.airspeed >= 0.8 * c.path.airspeed_mps &&
           std::fabs(dphi) <= 15.0 * M_PI / 180.0 && s.path_error <= 25.0;
  };
  const auto done = fly_until_ended(
      env, b, n, [](int, float*) {},
      [&](int64_t ep, const RowSnapshot& s) {
        if (!s.active || s.episode != ep || s.step == 0) return;  // parked, or on its next one
        if (!first_ok.count(ep) && ok(s)) first_ok[ep] = s.time_s;
        if (s.path_error > 25.0 && !first_ok.count(ep)) ++beyond;
        last[ep] = s;
      });
  int recovered = 0, stopped_in_recovery = 0;
  for (const EpisodeInfo& e : done) {
    if (e.index >= n) continue;
    INFO("episode " << e.index << " upset " << e.upset << " cause " << e.cause);
    REQUIRE(e.upset >= 1);
    if (first_ok.count(e.index)) {
      ++recovered;
      CHECK(e.recovery_s == Approx(first_ok[e.index]).margin(1e-9));
    } else {
      CHECK(std::isnan(e.recovery_s));
    }
    if (e.cause == "path_error") {
      const RowSnapshot& s = last.at(e.index);
      const bool in_recovery = !first_ok.count(e.index) && s.time_s < c.upset.recovery_s;
      if (in_recovery) {
        ++stopped_in_recovery;
        CHECK(s.path_error > 60.0);
      } else {
        CHECK(s.path_error > 25.0);
      }
    }
  }
  CHECK(recovered > 0);
  CHECK(beyond > 0);               // some episode flew on above 25 m while it recovered
  CHECK(stopped_in_recovery > 0);  // and some was stopped there, above the recovery limit
}
