// Recorder of the golden replay (docs/model.md §4, §6, §7, §8): flies FlightVecEnv through its
// public API with a fixed, non-trivial action sequence and writes what tools/env_replay.py needs to
// recompute every observation and reward from the equations: the states, references, commands,
// disturbances and outputs of every step (RowSnapshot), the paths and the primitive trims, and the
// constants of the config. Hidden: test/env/replay.sh runs it and then the script (CTest
// `env.golden_replay`). Measurement noise is off, because a snapshot does not expose the noise
// draws; wind, Dryden, Δ_C, the control delay and failures are on.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "hyperrl/env/flight_env.h"
#include "hyperrl/sim/aircraft.h"

using namespace hyperrl;
using namespace hyperrl::env;

namespace {

/// A CSV file written with round-trip precision (doubles %.17g, floats %.9g).
class Csv {
 public:
  explicit Csv(const std::string& path) : f_(std::fopen(path.c_str(), "w")) {
    REQUIRE(f_ != nullptr);
  }
  ~Csv() { std::fclose(f_); }
  Csv(const Csv&) = delete;
  Csv& operator=(const Csv&) = delete;
  Csv& s(const std::string& v) { return sep().raw(v.c_str()); }
  Csv& d(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return sep().raw(b);
  }
  Csv& f(float v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.9g", static_cast<double>(v));
    return sep().raw(b);
  }
  Csv& i(int64_t v) { return d(static_cast<double>(v)); }
  void end() {
    std::fputc('\n', f_);
    first_ = true;
  }

 private:
  Csv& sep() {
    if (!first_) std::fputc(',', f_);
    first_ = false;
    return *this;
  }
  Csv& raw(const char* v) {
    std::fputs(v, f_);
    return *this;
  }
  std::FILE* f_;
  bool first_ = true;
};

void write_meta(const std::string& dir, const FlightVecEnv& env) {
  const EnvConfig& c = env.config();
  const sim::AircraftParams& p = env.aircraft().p;
  Csv m(dir + "/meta.csv");
  m.s("key").s("value").end();
  auto kv = [&](const std::string& k, double v) { m.s(k).d(v).end(); };
  kv("dt", c.dt);
  kv("episode_steps", static_cast<double>(c.episode_steps()));
  kv("airspeed_nom", c.path.airspeed_mps);
  kv("k_s", c.virtual_vehicle.k_s);
  kv("rate_min", c.virtual_vehicle.rate_min);
  kv("rate_max", c.virtual_vehicle.rate_max);
  kv("roll_in", c.experimental.virtual_vehicle.roll_in_s);
  // the law of docs/model.md §4 as weights of (t̂ᵀv_I / V, 1, Ṽ_r / V); the tailwind test of
  // flight_env_test.cpp checks each law against its closed-form lag
  const ExperimentalConfig::VirtualVehicle::Weights w = c.experimental.virtual_vehicle.weights();
  kv("w_progress", w.progress);
  kv("w_clock", w.clock);
  kv("w_air", w.air);
  kv("n_valid_min", p.n_valid_min);
  kv("rate_raw", c.reward.rate_units == "raw" ? 1.0 : 0.0);
  for (int j = 0; j < 4; ++j) kv("rate_weight_" + std::to_string(j), c.reward.rate_weights[j]);
  kv("ground", c.termination.ground ? 1.0 : 0.0);
  kv("dE_max", p.dE_max);
  kv("dA_max", p.dA_max);
  kv("dR_max", p.dR_max);
  kv("elevator_stop_alpha", c.elevator_stop_alpha);  // with the pitching moment's coefficients
  kv("Cm_0", p.Cm_0);
  kv("Cm_alpha", p.Cm_alpha);
  kv("Cm_dE", p.Cm_dE);
  kv("n_min", p.n_min);
  kv("n_max", p.n_max);
  const ObsScaleConfig& o = c.obs_scale;
  kv("scale_omega", o.omega_radps);
  kv("scale_airspeed", o.airspeed_mps);
  kv("scale_phi", o.phi_rad);
  kv("scale_theta", o.theta_rad);
  kv("scale_psi", o.psi_rad);
  kv("scale_pos_body", o.pos_body_m);
  kv("scale_f", o.f_mps2);
  kv("scale_kappa", o.kappa_inv_m);
  kv("scale_gamma", o.gamma_rad);
  kv("scale_pos_ned", o.pos_ned_m);
  const RewardConfig& r = c.reward;
  kv("sparse", r.mode == "sparse" ? 1.0 : 0.0);
  kv("sparse_input_terms", r.sparse_input_terms ? 1.0 : 0.0);
  for (int j = 0; j < 9; ++j) {
    kv("k1_" + std::to_string(j), r.k1[j]);
    kv("k2_" + std::to_string(j), r.k2[j]);
    kv("tight_" + std::to_string(j), r.tight[j]);
    kv("loose_" + std::to_string(j), r.loose[j]);
  }
  kv("loose_value", r.loose_value);
  kv("k3", r.k3);
  kv("k4", r.k4);
  kv("margin_eps", r.margin_eps);
  kv("stall_margin_weight", r.stall_margin_weight);
  kv("V_stall", sim::stall_point(env.aircraft()).V_stall);  // closed form: dynamics_test.cpp
  kv("alpha_stall", sim::stall_point(env.aircraft()).alpha);
  kv("stall_margin_alpha", c.experimental.reward.stall_margin_alpha_rad);
  kv("stall_margin_load", c.experimental.reward.stall_margin_load);
  kv("noise", c.noise.enabled ? 1.0 : 0.0);
  kv("airspeed_filter_s", c.noise.airspeed_filter_s);
  kv("path_limit", c.mode == "train" ? c.termination.path_error_m : HUGE_VAL);
  kv("airspeed_min", c.termination.airspeed_min_mps);
  kv("airspeed_max", c.termination.airspeed_max_mps);
  kv("rate_max", c.termination.rate_max_rad_s);
  kv("path_error_max", c.termination.path_error_max_m);
  const bool dc = c.delta_c.enabled;
  const double mx[6] = {p.dCX_max, p.dCY_max, p.dCZ_max, p.dCl_max, p.dCm_max, p.dCn_max};
  const double rt[6] = {p.dCX_rate, p.dCY_rate, p.dCZ_rate, p.dCl_rate, p.dCm_rate, p.dCn_rate};
  for (int j = 0; j < 6; ++j) {
    kv("dc_max_" + std::to_string(j), dc ? mx[j] : 0.0);
    kv("dc_rate_" + std::to_string(j), rt[j]);
  }
}

void write_prims(const std::string& dir, const PrimitiveTable& t) {
  Csv c(dir + "/prims.csv");
  c.s("prim").s("kappa").s("gamma").s("phi").s("theta").s("p").s("q").s("r");
  for (int j = 0; j < 4; ++j) c.s("cmd" + std::to_string(j));
  for (int j = 0; j < 3; ++j) c.s("f" + std::to_string(j));
  c.s("chi_minus_psi").end();
  for (int i = 0; i < t.size(); ++i) {
    const sim::TrimResult& r = t[i].trim;
    c.i(i).d(t[i].kappa).d(t[i].gamma).d(r.phi).d(r.theta);
    c.d(r.x[sim::kP]).d(r.x[sim::kQ]).d(r.x[sim::kR]);
    for (int j = 0; j < 4; ++j) c.d(r.cmd[j]);
    for (int j = 0; j < 3; ++j) c.d(r.specific_force[j]);
    c.d(r.chi_minus_psi).end();
  }
}

void path_header(Csv& c) {
  c.s("row").s("episode").s("seg").s("t0").s("duration").s("x0").s("y0").s("z0").s("chi0");
  c.s("kappa").s("gamma").s("prim").end();
}

void write_path(Csv& c, int row, int64_t episode, const Path& p) {
  for (int k = 0; k < p.count; ++k) {
    const Segment& g = p.seg[k];
    c.i(row).i(episode).i(k).d(g.t0_s).d(g.duration_s).d(g.p0[0]).d(g.p0[1]).d(g.p0[2]);
    c.d(g.chi0_rad).d(g.kappa).d(g.gamma).i(g.prim).end();
  }
}

void step_header(Csv& c) {
  c.s("kind").s("row").s("k").s("episode").s("ep_step");
  for (int j = 0; j < kActDim; ++j) c.s("a" + std::to_string(j));
  c.s("out_reward").s("terminated").s("truncated").s("tau").s("segment");
  for (int j = 0; j < sim::kStateSize; ++j) c.s("x" + std::to_string(j));
  for (int j = 0; j < 4; ++j) c.s("cmd" + std::to_string(j));
  for (int j = 0; j < 4; ++j) c.s("cmd_ref" + std::to_string(j));
  for (int j = 0; j < 3; ++j) c.s("p_ref" + std::to_string(j));
  c.s("chi_ref").s("psi_ref").s("phi_ref").s("theta_ref");
  for (int j = 0; j < 3; ++j) c.s("omega_ref" + std::to_string(j));
  c.s("kappa").s("gamma").s("path_error").s("e_along");
  for (int j = 0; j < kLamDim; ++j) c.s("lam" + std::to_string(j));
  for (int j = 0; j < 3; ++j) c.s("wind" + std::to_string(j));
  for (int j = 0; j < 3; ++j) c.s("gust" + std::to_string(j));
  for (int j = 0; j < 6; ++j) c.s("dC" + std::to_string(j));
  c.s("airspeed");
  for (int j = 0; j < 3; ++j) c.s("f" + std::to_string(j));
  for (int j = 0; j < 3; ++j) c.s("v_ned" + std::to_string(j));
  c.s("reward");
  for (int j = 0; j < kObsDim; ++j) c.s("obs" + std::to_string(j));
  c.end();
}

/// One record: the snapshot `s` of `row` after step k (kind "step" or "final") or after a reset
/// ("reset"), with the action of the step, the env's output buffers and the observation it wrote.
void write_step(Csv& c, const char* kind, int row, int64_t k, const RowSnapshot& s,
                const float* act, float out_reward, int term, int trunc, const float* obs) {
  c.s(kind).i(row).i(k).i(s.episode).i(s.step);
  for (int j = 0; j < kActDim; ++j) c.f(act ? act[j] : 0.0f);
  c.f(out_reward).i(term).i(trunc).d(s.tau_s).i(s.segment);
  for (double v : s.x) c.d(v);
  for (double v : s.cmd) c.d(v);
  for (double v : s.cmd_ref) c.d(v);
  for (double v : s.p_ref) c.d(v);
  c.d(s.chi_ref).d(s.psi_ref).d(s.phi_ref).d(s.theta_ref);
  for (double v : s.omega_ref) c.d(v);
  c.d(s.kappa).d(s.gamma).d(s.path_error).d(s.e_along);
  for (double v : s.lam) c.d(v);
  for (double v : s.wind_steady) c.d(v);
  for (double v : s.gust_body) c.d(v);
  for (double v : s.delta_C) c.d(v);
  c.d(s.airspeed);
  for (double v : s.f_body) c.d(v);
  for (double v : s.v_ned) c.d(v);
  c.d(s.reward);
  for (int j = 0; j < kObsDim; ++j) c.f(obs[j]);
  c.end();
}

/// The action sequence: smooth sweeps of every channel plus, every 23rd step, one channel pushed
/// past ±1 (clipped by the env; its command saturates, so the barrier and rate terms are large).
float action(int row, int64_t k, int j) {
  const double t = static_cast<double>(k);
  double a = 0.3 * std::sin(0.11 * t + 1.7 * j + 0.9 * row) +
             0.2 * std::sin(0.031 * t * (j + 1) + 0.5 * row);
  if (k % 23 == 0 && j == (k / 23 + row) % kActDim) a = (k / 23) % 2 ? 1.6 : -1.6;
  return static_cast<float>(a);
}

/// Flies `rows` rows for `steps` steps and writes the four CSV files into `dir`.
void record(const std::string& dir, const EnvConfig& cfg, const EpisodeSet& set, int rows,
            int64_t steps) {
  FlightEnvOptions opt;
  opt.num_envs = rows;
  opt.threads = 1;
  opt.episodes = set;
  FlightVecEnv env(cfg, opt);
  env.set_capture_final(true);
  const int n = rows;
  std::vector<float> obs(n * kObsDim), lam(n * kLamDim), rew(n), fobs(n * kObsDim),
      flam(n * kLamDim), act(n * kActDim);
  std::vector<uint8_t> term(n), trunc(n);
  const StepOutputs out{obs.data(),   lam.data(),  rew.data(), term.data(),
                        trunc.data(), fobs.data(), flam.data()};
  write_meta(dir, env);
  write_prims(dir, *env.primitives());
  Csv paths(dir + "/paths.csv"), recs(dir + "/steps.csv");
  path_header(paths);
  step_header(recs);
  env.reset(out);
  for (int r = 0; r < n; ++r) {
    write_path(paths, r, env.episode_index(r), env.path(r));
    write_step(recs, "reset", r, 0, env.snapshot(r), nullptr, 0.0f, 0, 0, obs.data() + r * kObsDim);
  }
  int64_t ends = 0;
  for (int64_t k = 1; k <= steps; ++k) {
    for (int r = 0; r < n; ++r)
      for (int j = 0; j < kActDim; ++j) act[r * kActDim + j] = action(r, k, j);
    env.step(act.data(), out);
    for (int r = 0; r < n; ++r) {
      const float* a = act.data() + r * kActDim;
      if (term[r] || trunc[r]) {
        ++ends;
        write_step(recs, "final", r, k, env.final_snapshot(r), a, rew[r], term[r], trunc[r],
                   fobs.data() + r * kObsDim);
        write_path(paths, r, env.episode_index(r), env.path(r));
        write_step(recs, "reset", r, k, env.snapshot(r), nullptr, 0.0f, 0, 0,
                   obs.data() + r * kObsDim);
      } else {
        write_step(recs, "step", r, k, env.snapshot(r), a, rew[r], 0, 0, obs.data() + r * kObsDim);
      }
    }
  }
  // the record must cover episode ends (and their auto-resets), not only running steps
  REQUIRE(ends >= n);
}

}  // namespace

TEST_CASE("Golden replay recorder (run by test/env/replay.sh)", "[.env_replay]") {
  const char* out = std::getenv("HYPERRL_REPLAY_OUT");
  REQUIRE(out != nullptr);
  const std::string dir(out);
  EnvConfig c;  // wind, Dryden, Δ_C, delay and failures on (defaults)
  c.aircraft = std::string(HYPERRL_SOURCE_DIR) + "/configs/aircraft/cz150_surrogate.yaml";
  c.noise.enabled = false;  // the snapshot does not expose the noise draws
  c.mode = "eval";          // no 25 m stop: the aircraft flies its open-loop actions
  c.episode_s = 6.0;        // 150 steps: every row ends episodes by the time limit
  c.scenario.onset_max_fraction = 0.5;
  c.path.straight_min_s = 1.0;  // short segments: τ crosses several segment ends per episode
  c.path.straight_max_s = 2.0;
  c.path.turn_min_deg = 30.0;
  c.path.turn_max_deg = 90.0;
  // dense reward, training mixture (nominal, stuck from the start, stuck at an onset), the
  // airspeed-corrected virtual vehicle
  c.experimental.virtual_vehicle.law = "airspeed";
  c.noise.airspeed_filter_s = 0.5;     // the low-passed airspeed feeds the observation and the law
  c.reward.stall_margin_weight = 0.1;  // V margin only (the default's form)
  record(dir + "/dense", c, EpisodeSet{Protocol::kTrain, 11, 0, -1}, 6, 330);
  // sparse reward, flutter (λ_val changes every few steps); the other virtual-vehicle law and
  // rate units
  c.reward.mode = "sparse";
  c.experimental.virtual_vehicle.law = "blend";
  c.experimental.virtual_vehicle.blend = 0.3;
  c.reward.rate_units = "raw";
  c.reward.rate_weights = {1.0, 2.0, 0.5, 30.0};
  c.noise.airspeed_filter_s = 0.0;  // the raw airspeed
  c.reward.stall_margin_weight = 0.5;
  c.experimental.reward.stall_margin_alpha_rad =
      0.05;  // the α margin binds in some steps of the record
  c.experimental.reward.stall_margin_load =
      0.3;  // the lift-demand margin binds in the record's turns
  c.experimental.virtual_vehicle.roll_in_s =
      1.5;  // the trim references blend in over 1.5 s of path time
  record(dir + "/sparse", c, EpisodeSet{Protocol::kFlutter, 12, 0, -1}, 6, 330);
}
