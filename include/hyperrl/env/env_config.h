// The `env:` config section of the path-following task (docs/model.md §3–§8): disturbances,
// reference paths, virtual vehicle, failure scenarios, observation scales, reward and termination.
// Defaults are the paper's values where it gives them; every knob the paper leaves open is listed
// in docs/assumptions.md ("Environment").
#pragma once

#include <string>
#include <vector>

#include "hyperrl/config/config.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::env {

/// Steady horizontal wind, drawn once per episode (docs/model.md §3).
struct WindConfig {
  bool enabled = true;           // false: no steady wind
  double speed_min_mps = 3.0;    // magnitude ~ U[min, max], m/s
  double speed_max_mps = 5.0;    // m/s
  double heading_min_deg = 0.0;  // direction the air moves towards ~ U[min, max), deg from north
  double heading_max_deg = 360.0;

  void visit(config::Visitor& v);
};

/// Dryden turbulence, MIL-F-8785C low altitude, exactly discretised, gusts along body axes.
struct DrydenConfig {
  bool enabled = true;        // false: no gusts
  double w20_kt = 30.0;       // wind speed at 20 ft, kt (30 = "moderate"); σ_w = 0.1 W20
  double altitude_m = 100.0;  // altitude the scales and lengths are evaluated at, m (10..300)
  std::string v_model = "second_order";  // lateral gust: second_order (MIL-F-8785C) | first_order

  void visit(config::Visitor& v);
};

/// Gaussian measurement noise, one draw per channel per step (docs/model.md §3; paper §III-A).
struct NoiseConfig {
  bool enabled = true;        // false: the policy sees the true state
  double omega_radps = 0.01;  // σ of p, q, r, rad/s
  double airspeed_mps = 2.0;  // σ of V_r, m/s
  double phi_rad = 0.01;      // σ of φ, rad
  double theta_rad = 0.01;    // σ of θ, rad
  double psi_rad = 0.1;       // σ of ψ, rad
  double chi_rad = 0.02;      // σ of the course χ, rad
  double xy_m = 0.03;         // σ of north and east position, m
  double z_m = 0.01;          // σ of down position, m
  double f_mps2 = 0.03;       // σ of each specific-force axis, m/s^2
  // The flight computer's airspeed: the measurement through a first-order low-pass of this time
  // constant (0: the raw measurement), as the policy and the airspeed law see it; the filter starts
  // an episode at the true airspeed (docs/model.md §3).
  double airspeed_filter_s = 0.5;  // s

  void visit(config::Visitor& v);
};

/// Aerodynamic perturbations Δ_C: per channel a piecewise-linear walk towards uniform random
/// targets in [-max, max] at a per-episode speed; bounds and rate limits from the aircraft file.
struct DeltaCConfig {
  bool enabled = true;          // false: Δ_C = 0
  double speed_min_frac = 0.2;  // walk speed ~ U[min, max] · rate bound, -
  double speed_max_frac = 1.0;  // -

  void visit(config::Visitor& v);
};

/// Per-episode control delay d ~ U[0, max_fraction] · dt in the evaluation sets (the paper's "up to
/// one simulation step") and U[train_min_fraction, max_fraction] · dt in training episodes
/// (docs/model.md §3).
struct DelayConfig {
  bool enabled = true;              // false: d = 0 (one RK4 piece)
  double max_fraction = 1.0;        // upper bound of d as a fraction of dt, -
  double train_min_fraction = 1.0;  // lower bound of d in training episodes, fraction of dt, -

  void visit(config::Visitor& v);
};

/// Lemniscate-like reference paths from motion primitives (docs/model.md §4).
struct PathConfig {
  double airspeed_mps = 21.0;                                       // V_nom of every primitive, m/s
  std::vector<double> kappa_set = {-0.02, -0.012, 0.012, 0.02};     // turn curvatures, 1/m
  std::vector<double> gamma_set = {-0.21, -0.11, 0.0, 0.11, 0.21};  // turn flight-path angles, rad
  double straight_min_s = 4.0;    // straight-and-level segment duration ~ U[min, max], s
  double straight_max_s = 10.0;   // s
  double turn_min_deg = 180.0;    // turn angle ~ U[min, max], deg
  double turn_max_deg = 360.0;    // deg
  bool alternate_turns = true;    // true: turn directions alternate (figure-of-eight-like)
  double altitude_m = 100.0;      // start altitude, m
  double altitude_min_m = 50.0;   // a turn's γ is drawn among those ending inside [min, max], m
  double altitude_max_m = 250.0;  // m
  double start_offset_m = 2.0;    // initial horizontal position offset ~ U[-x, x] per axis, m
  double start_offset_z_m = 1.0;  // initial vertical offset ~ U[-x, x], m
  double start_heading_offset_rad = 0.05;  // initial heading offset ~ U[-x, x], rad

  void visit(config::Visitor& v);
};

/// Virtual vehicle (docs/model.md §4): τ⁺ = τ + Δt · clip(r, rate_min, rate_max) with the
/// progress law r = (t̂ᵀ v_I + k_s e_along) / V_nom (it follows the aircraft's own progress; the
/// other laws are experimental, ExperimentalConfig).
struct VirtualVehicleConfig {
  double k_s = 0.5;       // along-track gain, 1/s
  double rate_min = 0.0;  // lower clip of dτ/dt, -
  double rate_max = 2.0;  // upper clip of dτ/dt, -

  void visit(config::Visitor& v);
};

/// Time-varying "flutter" failure (evaluation only; paper §IV-C).
struct FlutterConfig {
  double duration_min_s = 1.0;  // flutter duration ~ U[min, max], s
  double duration_max_s = 10.0;
  double hold_min_s = 0.2;  // each value held ~ U[min, max], s
  double hold_max_s = 1.0;
  double half_width = 0.2;  // values ~ U[λ̄ − w, λ̄ + w], -
  // what the policy is shown of a flutter: "deflection" (its λ_val as it jumps) or "centre" (λ̄
  // throughout, λ frozen at the centre; a diagnostic, `hyperrl eval --lambda centre`)
  std::string observed = "deflection";

  void visit(config::Visitor& v);
};

/// Failure scenarios: the training mixture and the evaluation sets (docs/model.md §5).
struct ScenarioConfig {
  double p_nominal = 0.2;      // training mixture probabilities (sum to 1)
  double p_stuck_start = 0.4;  // stuck for the whole episode
  double p_stuck_onset = 0.4;  // stuck from a random onset on
  std::vector<double> lambda_train = {-0.5, -0.25, 0.0, 0.25, 0.5};  // Λ_train, fraction of δ_sat
  std::vector<double> lambda_eval = {-0.5,  -0.375, -0.25, -0.125, 0.0,
                                     0.125, 0.25,   0.375, 0.5};  // Λ_eval
  double onset_max_fraction = 0.7;  // onset step ~ U{1, ..., fraction · episode steps}, -
  FlutterConfig flutter;

  void visit(config::Visitor& v);
};

/// Upset-recovery episodes (docs/model.md §5, "Upsets"): a share of the episodes starts in an
/// unusual state instead of at its first segment's trim, one of three kinds drawn with equal
/// probability, and a training episode is not stopped at the path-error limit while it recovers.
struct UpsetConfig {
  double share = 0.0;       // share of training episodes that start in an upset (0: none)
  double eval_share = 0.0;  // share of evaluation-set episodes (a recovery test; 0: none)
  // bank: |φ| ~ U[min, max] on either side, the rest of the trim state kept
  double bank_min_deg = 60.0, bank_max_deg = 90.0;
  // nose-high and slow: θ raised by U[min, max] with the velocity (so the path climbs), airspeed
  // scaled by U[slow_min, slow_max]
  double pitch_min_deg = 20.0, pitch_max_deg = 40.0;
  double slow_min = 0.6, slow_max = 0.8;
  // stalled: α ~ U[min, max] · α_stall with the airspeed scaled as nose-high's, attitude kept (the
  // path falls); the departures the policies flew into reached 2.8 α_stall at 13 m/s
  double alpha_min = 1.5, alpha_max = 3.0;
  // recovered: α below the stall angle, V_r at least recovered_airspeed · V_nom, |φ − φ_ref| within
  // recovered_bank_deg and the path error within termination.path_error_m; until then (or until
  // recovery_s passes) training stops an episode only above recovery_path_error_m
  double recovered_airspeed = 0.8;
  double recovered_bank_deg = 15.0;
  double recovery_s = 10.0;
  double recovery_path_error_m = 100.0;

  void visit(config::Visitor& v);
};

/// Fixed observation scales: entry / scale, then clipped to [-1, 1]. Commands are scaled by their
/// saturation limits (δE_sat, δA_sat, δR_sat, n_max); margins, sin and cos are not scaled.
struct ObsScaleConfig {
  double omega_radps = 2.0;               // body-rate error, rad/s
  double airspeed_mps = 10.0;             // airspeed error, m/s
  double phi_rad = 1.5707963267948966;    // roll error, rad
  double theta_rad = 1.5707963267948966;  // pitch error, rad
  double psi_rad = 3.141592653589793;     // wrapped heading error, rad
  double pos_body_m = 25.0;               // body-axis position error, m
  double f_mps2 = 20.0;                   // specific-force error, m/s^2
  double kappa_inv_m = 0.02;              // curvature, 1/m
  double gamma_rad = 0.21;                // flight-path angle, rad
  double pos_ned_m = 25.0;                // inertial position error, m

  void visit(config::Visitor& v);
};

/// Reward (docs/model.md §7): dense normalised exponentials, or the paper's sparse banded Remark.
struct RewardConfig {
  std::string mode = "dense";  // dense | sparse
  // tracking terms in order (p, q, r, φ, θ, χ, x_b, y_b, z_b)
  std::vector<double> k1 = {0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.5, 0.5, 0.5};     // weights, -
  std::vector<double> k2 = {1.0, 1.0, 1.0, 5.0, 5.0, 5.0, 0.37, 0.37, 0.37};  // rates, 1/unit
  double k3 = 0.02;  // barrier weight on Σ log(m + eps), -
  double k4 = 0.2;   // rate penalty on ‖Δδ_cmd / s‖² (scaled) or ‖Δδ_cmd‖² (raw), -
  std::string rate_units = "scaled";  // scaled: Δδ_cmd / s (action units) | raw: rad and rev/s
  std::vector<double> rate_weights = {1.5, 1.5, 3.0, 10.0};  // per channel (dE, dA, dR, n), -
  double margin_eps = 1e-6;                                  // eps inside the barrier log, -
  // stall-margin barrier k_V log(m_V + eps) on the true airspeed,
  // m_V = clip((V_r − V_stall) / (V_nom − V_stall), 0, 1) (docs/model.md §7; weight 0: off, the
  // paper's reward); experimental α and lift-demand margins join the min (ExperimentalConfig)
  double stall_margin_weight = 0.5;
  // sparse mode: per term 1 inside `tight`, `loose_value` inside `loose`, else 0 (rad/s, rad, m)
  std::vector<double> tight = {0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 1.0, 1.0, 1.0};
  std::vector<double> loose = {0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 5.0, 5.0, 5.0};
  double loose_value = 0.3;        // reward of a term inside the loose band, -
  bool sparse_input_terms = true;  // sparse mode keeps the barrier and rate terms

  void visit(config::Visitor& v);
};

/// Switches kept from A/Bs that were measured and not adopted (docs/assumptions.md, "Experimental
/// switches", with the evidence against each). All are off by default, none is
/// part of the shipped configuration, and any may be removed. YAML section `env.experimental:`;
/// the keys' earlier homes (env.virtual_vehicle.law, ...) are read as aliases (old run files).
struct ExperimentalConfig {
  /// Other virtual-vehicle laws (docs/model.md §4), in r = w_p t̂ᵀv_I / V_nom + w_c + w_a Ṽ_r /
  /// V_nom
  /// + k_s e_along / V_nom: progress (1, 0, 0; the default), clock (0, 1, 0: the first
  /// environment's law), blend (w, 1 − w, 0), airspeed (1, 1, −1: wind makes no along-track lag).
  struct VirtualVehicle {
    std::string law = "progress";  // progress | blend | clock | airspeed
    double blend = 0.5;            // w of the blend law (1 = progress, 0 = clock), -
    // the trim references (φ, θ, ω, δ, f, χ − ψ) of a segment after the first blend in linearly
    // from the previous segment's over this much path time, s; 0: they step (the paper's)
    double roll_in_s = 0.0;
    /// The law as the weights of (t̂ᵀv_I / V_nom, 1, Ṽ_r / V_nom) in dτ/dt (the only place a law
    /// name becomes numbers).
    struct Weights {
      double progress, clock, air;
    };
    Weights weights() const;
    void visit(config::Visitor& v);
  };
  /// More margins inside the stall-margin barrier's min (docs/model.md §7).
  struct Reward {
    // m_α = clip((α_stall − α) / (α_stall − stall_margin_alpha_rad), 0, 1); 0: off (m_α = 1)
    double stall_margin_alpha_rad = 0.0;  // rad, < the stall angle
    // lift demand: c = (V_stall / V_r)² / cos φ is the share of C_Lmax a level turn at this bank
    // and airspeed needs; m_n = clip(1 − (c − c_m) / (1 − c_m), 0, 1); c_m = stall_margin_load,
    // 0: off
    double stall_margin_load = 0.0;
    void visit(config::Visitor& v);
  };
  /// An angle-of-attack limiter between the policy and the elevator (docs/model.md §2): the
  /// elevator command the aircraft receives is raised (nose-down) by alpha_gain · (α −
  /// alpha_limit_rad) whenever the true α of the last step exceeds the limit, then clipped to the
  /// elevator's limits. The reward and the observation keep the policy's own command.
  struct Envelope {
    double alpha_limit_rad =
        0.0;                  // α above which the limiter acts, rad (< the stall angle; 0: off)
    double alpha_gain = 4.0;  // rad of nose-down elevator per rad of α above the limit, -
    void visit(config::Visitor& v);
  };
  VirtualVehicle virtual_vehicle;
  Reward reward;
  Envelope envelope;

  void visit(config::Visitor& v);
};

/// Episode ends (docs/model.md §8).
struct TerminationConfig {
  double path_error_m = 25.0;      // training terminates above this path error, m (eval never)
  double airspeed_min_mps = 5.0;   // terminate below, m/s
  double airspeed_max_mps = 60.0;  // terminate above, m/s
  bool ground = true;  // true: reaching altitude 0 (p_d >= 0) ends the episode (cause ground)
  double departure_hold_s = 1.0;  // departure flag: α above the stall angle this long, s (no end)
  // A finite but absurd state is a divergence too (cause `bounds`): a body rate beyond this (the
  // airframe's largest in normal flight is about 3 rad/s) or a path error beyond the next.
  double rate_max_rad_s = 40.0;
  double path_error_max_m = 5000.0;

  void visit(config::Visitor& v);
};

/// The whole `env:` section.
struct EnvConfig {
  std::string aircraft = "configs/aircraft/cz150_surrogate.yaml";  // airframe file
  std::vector<std::string> aircraft_set;  // overrides of the airframe file, "section.key=value"
  std::string mode =
      "train";              // train (mixture, 25 m termination) | eval (fixed sets, no 25 m stop)
  double dt = 0.04;         // control and integration step, s
  double episode_s = 60.0;  // time limit, s (truncation)
  int64_t eval_seed = 20240601;  // seed of the reported evaluation sets (see eval_set)
  // An elevator stop (docs/model.md §2): the nose-up elevator command ends at the deflection that
  // trims elevator_stop_alpha · α_stall in straight flight (sim::elevator_trimming), for every
  // controller; 0: the airframe's full travel (−δE_max)
  double elevator_stop_alpha = 0.8;
  WindConfig wind;
  DrydenConfig dryden;
  NoiseConfig noise;
  DeltaCConfig delta_c;
  DelayConfig delay;
  PathConfig path;
  VirtualVehicleConfig virtual_vehicle;
  ScenarioConfig scenario;
  UpsetConfig upset;
  ObsScaleConfig obs_scale;
  RewardConfig reward;
  TerminationConfig termination;
  ExperimentalConfig experimental;

  /// Episode length in steps, round(episode_s / dt).
  int64_t episode_steps() const;
  /// Episodes [first, first + count) of a fixed evaluation set, keyed by eval_seed: the sets that
  /// `hyperrl eval`, `fly` and `simulate` report (the only place an evaluation set is made).
  EpisodeSet eval_set(Protocol protocol, int64_t count, int64_t first = 0) const;
  void visit(config::Visitor& v);
};

/// Loads an `env:` section from a YAML file (keys under `env:`), with --set overrides such as
/// "env.noise.enabled=false". An empty path means the defaults (overrides still apply).
/// The airframe of `cfg`: cfg.aircraft with cfg.aircraft_set applied (every user of the env's
/// aircraft loads it here).
sim::Aircraft load_aircraft(const EnvConfig& cfg);

/// Whether a file given to load_env_config must have an env: section. An env file (`--env`,
/// the Python module's config=) must: a typo such as `evn:` would otherwise run on the defaults
/// without a word. An experiment file may leave env: out (the defaults).
enum class EnvSection { kOptional, kRequired };

/// The env: section of `path` ("": the defaults) with `--set`-style overrides applied.
EnvConfig load_env_config(const std::string& path, const std::vector<std::string>& overrides = {},
                          EnvSection section = EnvSection::kOptional);

}  // namespace hyperrl::env
