// The `env:` config section: field lists, rules and cross-field checks (docs/model.md §3–§8).
#include "hyperrl/env/env_config.h"

#include <algorithm>
#include <cmath>

#include "hyperrl/core/error.h"

namespace hyperrl::env {
namespace {

using config::at_least;
using config::list_size;
using config::non_empty;
using config::non_negative;
using config::one_of;
using config::positive;
using config::range;

/// Adds a problem when lo > hi (two fields of one section).
void check_order(config::Visitor& v, const char* key_hi, double lo, double hi) {
  if (v.reading() && lo > hi)
    v.fail(key_hi, "must be >= the matching minimum (" + std::to_string(lo) + "), got " +
                       std::to_string(hi));
}

}  // namespace

void WindConfig::visit(config::Visitor& v) {
  v.field("enabled", enabled);
  v.field("speed_min_mps", speed_min_mps, range(0, 30));
  v.field("speed_max_mps", speed_max_mps, range(0, 30));
  v.field("heading_min_deg", heading_min_deg, range(-360, 360));
  v.field("heading_max_deg", heading_max_deg, range(-360, 720));
  check_order(v, "speed_max_mps", speed_min_mps, speed_max_mps);
  check_order(v, "heading_max_deg", heading_min_deg, heading_max_deg);
}

void DrydenConfig::visit(config::Visitor& v) {
  v.field("enabled", enabled);
  v.field("w20_kt", w20_kt, range(0, 100));
  v.field("altitude_m", altitude_m, range(10, 300));  // MIL-F-8785C low-altitude model: h < 1000 ft
  v.field("v_model", v_model, one_of({"second_order", "first_order"}));
}

void NoiseConfig::visit(config::Visitor& v) {
  v.field("enabled", enabled);
  v.field("omega_radps", omega_radps, non_negative());
  v.field("airspeed_mps", airspeed_mps, non_negative());
  v.field("phi_rad", phi_rad, non_negative());
  v.field("theta_rad", theta_rad, non_negative());
  v.field("psi_rad", psi_rad, non_negative());
  v.field("chi_rad", chi_rad, non_negative());
  v.field("xy_m", xy_m, non_negative());
  v.field("z_m", z_m, non_negative());
  v.field("f_mps2", f_mps2, non_negative());
  v.field("airspeed_filter_s", airspeed_filter_s, range(0, 60));
}

void DeltaCConfig::visit(config::Visitor& v) {
  v.field("enabled", enabled);
  v.field("speed_min_frac", speed_min_frac, range(0, 1));
  v.field("speed_max_frac", speed_max_frac, range(0, 1));
  check_order(v, "speed_max_frac", speed_min_frac, speed_max_frac);
}

void DelayConfig::visit(config::Visitor& v) {
  v.field("enabled", enabled);
  v.field("max_fraction", max_fraction, range(0, 1));
  v.field("train_min_fraction", train_min_fraction, range(0, 1));
  check_order(v, "max_fraction", train_min_fraction, max_fraction);
}

void PathConfig::visit(config::Visitor& v) {
  v.field("airspeed_mps", airspeed_mps, range(5, 60));
  v.field("kappa_set", kappa_set, non_empty());
  v.field("gamma_set", gamma_set, non_empty());
  v.field("straight_min_s", straight_min_s, positive());
  v.field("straight_max_s", straight_max_s, positive());
  v.field("turn_min_deg", turn_min_deg, range(1, 3600));
  v.field("turn_max_deg", turn_max_deg, range(1, 3600));
  v.field("alternate_turns", alternate_turns);
  v.field("altitude_m", altitude_m, positive());
  v.field("altitude_min_m", altitude_min_m, non_negative());
  v.field("altitude_max_m", altitude_max_m, positive());
  v.field("start_offset_m", start_offset_m, range(0, 20));
  v.field("start_offset_z_m", start_offset_z_m, range(0, 20));
  v.field("start_heading_offset_rad", start_heading_offset_rad, range(0, 1));
  check_order(v, "straight_max_s", straight_min_s, straight_max_s);
  check_order(v, "turn_max_deg", turn_min_deg, turn_max_deg);
  check_order(v, "altitude_max_m", altitude_min_m, altitude_max_m);
  if (v.reading()) {
    for (double k : kappa_set)
      if (!(std::fabs(k) > 0.0) || std::fabs(k) > 0.2)
        v.fail("kappa_set",
               "turn curvatures must be non-zero with |κ| <= 0.2 1/m, got " + std::to_string(k));
    for (double g : gamma_set)
      if (std::fabs(g) > 0.5)
        v.fail("gamma_set",
               "flight-path angles must satisfy |γ| <= 0.5 rad, got " + std::to_string(g));
    if (altitude_m < altitude_min_m || altitude_m > altitude_max_m)
      v.fail("altitude_m",
             "must lie inside [altitude_min_m, altitude_max_m], got " + std::to_string(altitude_m));
  }
}

void VirtualVehicleConfig::visit(config::Visitor& v) {
  v.field("k_s", k_s, non_negative());
  v.field("rate_min", rate_min, range(0, 1));
  v.field("rate_max", rate_max, range(1, 10));
  v.moved("law", "env.experimental.virtual_vehicle.law");
  v.moved("blend", "env.experimental.virtual_vehicle.blend");
  v.moved("roll_in_s", "env.experimental.virtual_vehicle.roll_in_s");
}

void FlutterConfig::visit(config::Visitor& v) {
  v.field("duration_min_s", duration_min_s, positive());
  v.field("duration_max_s", duration_max_s, positive());
  v.field("hold_min_s", hold_min_s, positive());
  v.field("hold_max_s", hold_max_s, positive());
  v.field("half_width", half_width, range(0, 1));
  v.field("observed", observed, one_of({"deflection", "centre"}));
  check_order(v, "duration_max_s", duration_min_s, duration_max_s);
  check_order(v, "hold_max_s", hold_min_s, hold_max_s);
}

void ScenarioConfig::visit(config::Visitor& v) {
  v.field("p_nominal", p_nominal, range(0, 1));
  v.field("p_stuck_start", p_stuck_start, range(0, 1));
  v.field("p_stuck_onset", p_stuck_onset, range(0, 1));
  v.field("lambda_train", lambda_train, [] {
    config::Rule r = range(-1, 1);
    r.non_empty = true;
    return r;
  }());
  v.field("lambda_eval", lambda_eval, [] {
    config::Rule r = range(-1, 1);
    r.non_empty = true;
    return r;
  }());
  v.field("onset_max_fraction", onset_max_fraction, config::open_closed(0, 1));
  v.section("flutter", flutter);
  if (v.reading()) {
    const double s = p_nominal + p_stuck_start + p_stuck_onset;
    if (std::fabs(s - 1.0) > 1e-9)
      v.fail("p_stuck_onset",
             "p_nominal + p_stuck_start + p_stuck_onset must be 1, got " + std::to_string(s));
  }
}

void ObsScaleConfig::visit(config::Visitor& v) {
  v.field("omega_radps", omega_radps, positive());
  v.field("airspeed_mps", airspeed_mps, positive());
  v.field("phi_rad", phi_rad, positive());
  v.field("theta_rad", theta_rad, positive());
  v.field("psi_rad", psi_rad, positive());
  v.field("pos_body_m", pos_body_m, positive());
  v.field("f_mps2", f_mps2, positive());
  v.field("kappa_inv_m", kappa_inv_m, positive());
  v.field("gamma_rad", gamma_rad, positive());
  v.field("pos_ned_m", pos_ned_m, positive());
}

void ExperimentalConfig::VirtualVehicle::visit(config::Visitor& v) {
  v.field("law", law, one_of({"airspeed", "progress", "clock", "blend"}));
  v.field("blend", blend, range(0, 1));
  v.field("roll_in_s", roll_in_s, range(0, 10));
}

ExperimentalConfig::VirtualVehicle::Weights ExperimentalConfig::VirtualVehicle::weights() const {
  if (law == "clock") return {0.0, 1.0, 0.0};
  if (law == "blend") return {blend, 1.0 - blend, 0.0};
  if (law == "airspeed") return {1.0, 1.0, -1.0};
  return {1.0, 0.0, 0.0};  // progress
}

void ExperimentalConfig::Reward::visit(config::Visitor& v) {
  v.field("stall_margin_alpha_rad", stall_margin_alpha_rad, non_negative());
  v.field("stall_margin_load", stall_margin_load, [] {
    config::Rule r = range(0.0, 1.0);
    r.hi_open = true;  // c_m < 1: the margin falls to 0 at c = 1
    return r;
  }());
}

void ExperimentalConfig::Envelope::visit(config::Visitor& v) {
  v.field("alpha_limit_rad", alpha_limit_rad, non_negative());
  v.field("alpha_gain", alpha_gain, non_negative());
}

void ExperimentalConfig::visit(config::Visitor& v) {
  v.section("virtual_vehicle", virtual_vehicle);
  v.section("reward", reward);
  v.section("envelope", envelope);
}

void RewardConfig::visit(config::Visitor& v) {
  v.field("mode", mode, one_of({"dense", "sparse"}));
  config::Rule nine = list_size(9);
  nine.lo = 0.0;
  v.field("k1", k1, nine);
  v.field("k2", k2, nine);
  v.field("k3", k3, non_negative());
  v.field("k4", k4, non_negative());
  v.field("rate_units", rate_units, one_of({"scaled", "raw"}));
  v.field("rate_weights", rate_weights, [] {
    config::Rule r = list_size(4);
    r.lo = 0.0;
    return r;
  }());
  v.field("margin_eps", margin_eps, positive());
  v.field("stall_margin_weight", stall_margin_weight, non_negative());
  v.moved("stall_margin_alpha_rad", "env.experimental.reward.stall_margin_alpha_rad");
  v.moved("stall_margin_load", "env.experimental.reward.stall_margin_load");
  v.field("tight", tight, nine);
  v.field("loose", loose, nine);
  v.field("loose_value", loose_value, range(0, 1));
  v.field("sparse_input_terms", sparse_input_terms);
  if (v.reading() && tight.size() == 9 && loose.size() == 9) {
    for (int i = 0; i < 9; ++i)
      if (tight[i] > loose[i]) {
        v.fail("loose", "every loose band must be >= its tight band (term " + std::to_string(i) +
                            ": " + std::to_string(tight[i]) + " > " + std::to_string(loose[i]) +
                            ")");
        break;
      }
  }
}

void TerminationConfig::visit(config::Visitor& v) {
  v.field("path_error_m", path_error_m, positive());
  v.field("airspeed_min_mps", airspeed_min_mps, non_negative());
  v.field("airspeed_max_mps", airspeed_max_mps, positive());
  check_order(v, "airspeed_max_mps", airspeed_min_mps, airspeed_max_mps);
  v.field("ground", ground);
  v.field("departure_hold_s", departure_hold_s, non_negative());
  v.field("rate_max_rad_s", rate_max_rad_s, positive());
  v.field("path_error_max_m", path_error_max_m, positive());
}

EpisodeSet EnvConfig::eval_set(Protocol protocol, int64_t count, int64_t first) const {
  if (protocol == Protocol::kTrain) throw Error("eval_set: 'train' is not an evaluation protocol");
  return EpisodeSet{protocol, static_cast<uint64_t>(eval_seed), first, count};
}

int64_t EnvConfig::episode_steps() const {
  return static_cast<int64_t>(std::llround(episode_s / dt));
}

void UpsetConfig::visit(config::Visitor& v) {
  v.field("share", share, range(0, 1));
  v.field("eval_share", eval_share, range(0, 1));
  v.field("bank_min_deg", bank_min_deg, range(0, 180));
  v.field("bank_max_deg", bank_max_deg, range(0, 180));
  check_order(v, "bank_max_deg", bank_min_deg, bank_max_deg);
  v.field("pitch_min_deg", pitch_min_deg, range(0, 80));
  v.field("pitch_max_deg", pitch_max_deg, range(0, 80));
  check_order(v, "pitch_max_deg", pitch_min_deg, pitch_max_deg);
  v.field("slow_min", slow_min, config::open_closed(0, 1));
  v.field("slow_max", slow_max, config::open_closed(0, 1));
  check_order(v, "slow_max", slow_min, slow_max);
  v.field("alpha_min", alpha_min, range(0, 3));
  v.field("alpha_max", alpha_max, range(0, 3));
  check_order(v, "alpha_max", alpha_min, alpha_max);
  v.field("recovered_airspeed", recovered_airspeed, range(0, 1));
  v.field("recovered_bank_deg", recovered_bank_deg, config::open_closed(0, 180));
  v.field("recovery_s", recovery_s, non_negative());
  v.field("recovery_path_error_m", recovery_path_error_m, positive());
}

void EnvConfig::visit(config::Visitor& v) {
  v.field("aircraft", aircraft, non_empty());
  v.field("aircraft_set", aircraft_set);
  v.field("mode", mode, one_of({"train", "eval"}));
  v.field("dt", dt, config::open_closed(0, 0.5));
  v.field("episode_s", episode_s, config::open_closed(0, 3600));
  v.field("eval_seed", eval_seed, non_negative());
  v.field("elevator_stop_alpha", elevator_stop_alpha, [] {
    config::Rule r = range(0.0, 1.0);
    r.hi_open = true;  // a stop at the stall itself stops nothing
    return r;
  }());
  v.section("wind", wind);
  v.section("dryden", dryden);
  v.section("noise", noise);
  v.section("delta_c", delta_c);
  v.section("delay", delay);
  v.section("path", path);
  v.section("virtual_vehicle", virtual_vehicle);
  v.section("scenario", scenario);
  v.section("upset", upset);
  v.section("obs_scale", obs_scale);
  v.section("reward", reward);
  v.section("termination", termination);
  v.moved("envelope", "env.experimental.envelope");
  v.section("experimental", experimental);
  if (v.reading() && episode_s / dt < 1.0)
    v.fail("episode_s", "must be at least one step (dt = " + std::to_string(dt) + " s)");
}

sim::Aircraft load_aircraft(const EnvConfig& cfg) {
  return sim::load_aircraft(cfg.aircraft, cfg.aircraft_set);
}

EnvConfig load_env_config(const std::string& path, const std::vector<std::string>& overrides,
                          EnvSection section) {
  config::Document doc = path.empty() ? config::Document::parse("{}", "<defaults>")
                                      : config::Document::load_file(path);
  if (!path.empty() && section == EnvSection::kRequired) {
    const std::vector<std::string> keys = doc.top_level_keys();
    if (std::find(keys.begin(), keys.end(), "env") == keys.end()) {
      std::string found;
      for (const auto& k : keys) found += (found.empty() ? "" : ", ") + k;
      throw config::ConfigError(
          {{path, "line 1", "env",
            "the file has no env: section (top-level keys: " + (found.empty() ? "none" : found) +
                "); environment keys live under env:"}});
    }
  }
  for (const auto& o : overrides) doc.set(o);
  EnvConfig c;
  config::read(doc, "env", false, [&](config::Visitor& v) { c.visit(v); });
  return c;
}

}  // namespace hyperrl::env
