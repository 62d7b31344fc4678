// `hyperrl trim`: solves one trim (V, κ, γ[, stuck actuator]) and prints it as YAML, or the whole
// κ×γ grid as the surrogate report's §4.2 table (docs/model.md §2; the CZ-150 surrogate report
// §4.1–4.2).
#include "hyperrl/sim/trim.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "hyperrl/core/error.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::cli {
namespace {

/// "right_aileron=0.5" -> mode and λ_val.
void parse_stuck(const std::string& s, sim::TrimRequest& r) {
  if (s.empty()) return;
  const auto eq = s.find('=');
  if (eq == std::string::npos)
    throw Error("--stuck: expected ACTUATOR=LAMBDA (e.g. right_aileron=0.5), got '" + s + "'");
  const std::string name = s.substr(0, eq), val = s.substr(eq + 1);
  if (name == "right_aileron")
    r.mode = sim::TrimMode::kStuckRightAileron;
  else if (name == "left_aileron")
    r.mode = sim::TrimMode::kStuckLeftAileron;
  else if (name == "rudder")
    r.mode = sim::TrimMode::kStuckRudder;
  else
    throw Error("--stuck: unknown actuator '" + name +
                "' (one of right_aileron, left_aileron, rudder)");
  try {
    std::size_t used = 0;
    r.stuck_lambda = std::stod(val, &used);
    if (used != val.size()) throw std::invalid_argument(val);
  } catch (const std::exception&) {
    throw Error("--stuck: lambda must be a number in [-1, 1], got '" + val + "'");
  }
  if (r.stuck_lambda < -1.0 || r.stuck_lambda > 1.0)
    throw Error("--stuck: lambda must be in [-1, 1], got " + val);
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v == 0.0 ? 0.0 : v);
  return buf;
}

void print_yaml(const std::string& file, const sim::TrimResult& t) {
  const auto& x = t.x;
  const auto& r = t.request;
  // "key: value", units as aligned comments
  auto line = [](const std::string& key, const std::string& value, const char* unit) {
    std::string s = key + ": " + value;
    if (*unit) s += std::string(s.size() < 28 ? 28 - s.size() : 1, ' ') + "# " + unit;
    std::cout << s << "\n";
  };
  line("aircraft", file, "");
  line("airspeed", num(r.airspeed), "m/s");
  line("kappa", num(r.kappa), "1/m");
  line("gamma", num(r.gamma), "rad");
  line("stuck", sim::to_string(r.mode), "");
  if (r.mode != sim::TrimMode::kNominal) line("lambda_val", num(r.stuck_lambda), "-");
  line("alpha", num(t.alpha), "rad");
  line("beta", num(t.beta), "rad");
  line("phi", num(t.phi), "rad");
  line("theta", num(t.theta), "rad");
  line("dE", num(x[sim::kDE]), "rad");
  line("dA_l", num(x[sim::kDAl]), "rad");
  line("dA_r", num(x[sim::kDAr]), "rad");
  line("dR", num(x[sim::kDR]), "rad");
  line("n", num(x[sim::kN]), "rev/s");
  line("thrust", num(t.thrust), "N");
  line("chi_minus_psi", num(t.chi_minus_psi), "rad");
  line("residual", num(t.residual), "max |f| of the 7 trim equations");
  line("command",
       "[" + num(t.cmd[0]) + ", " + num(t.cmd[1]) + ", " + num(t.cmd[2]) + ", " + num(t.cmd[3]) +
           "]",
       "[dE rad, dA rad, dR rad, n rev/s]");
  line("specific_force",
       "[" + num(t.specific_force[0]) + ", " + num(t.specific_force[1]) + ", " +
           num(t.specific_force[2]) + "]",
       "body axes, m/s^2");
}

}  // namespace

void add_trim_command(CLI::App& app) {
  struct Opts {
    std::string aircraft;
    std::vector<std::string> sets;
    double airspeed = 0.0, kappa = 0.0, gamma = 0.0;
    std::string stuck;
    bool grid = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("trim", "Solve a trim (V, kappa, gamma) and print it as YAML");
  sub->add_option("--aircraft", o->aircraft, "aircraft YAML (configs/aircraft/*.yaml)")->required();
  auto* v = sub->add_option("--airspeed", o->airspeed, "airspeed V, m/s")
                ->check(CLI::Range(sim::TrimBounds::airspeed_min, sim::TrimBounds::airspeed_max));
  sub->add_option("--kappa", o->kappa, "inverse horizontal turn radius, 1/m (> 0 right)")
      ->capture_default_str()
      ->check(CLI::Range(-sim::TrimBounds::kappa_max, sim::TrimBounds::kappa_max));
  sub->add_option("--gamma", o->gamma, "flight-path angle, rad (> 0 climb)")
      ->capture_default_str()
      ->check(CLI::Range(-sim::TrimBounds::gamma_max, sim::TrimBounds::gamma_max));
  sub->add_option("--stuck", o->stuck,
                  "stuck actuator: right_aileron|left_aileron|rudder=LAMBDA (deflection "
                  "LAMBDA * saturation)");
  auto* g = sub->add_flag("--grid", o->grid,
                          "print the kappa x gamma grid of the aircraft's trim_reference at "
                          "V_nom (or --airspeed) as a table");
  g->excludes("--kappa")->excludes("--gamma");
  sub->add_option("--set", o->sets, "override an aircraft parameter: --set environment.rho=1.15");
  on_run(sub, [o, v] {
    const sim::Aircraft ac = sim::load_aircraft(o->aircraft, o->sets);
    sim::TrimRequest r;
    parse_stuck(o->stuck, r);
    if (o->grid) {
      const double V = v->count() ? o->airspeed : ac.p.V_nom;
      std::vector<sim::TrimResult> trims;
      for (double k : ac.p.kappa_set) {
        for (double gm : ac.p.gamma_set) {
          sim::TrimRequest q = r;
          q.airspeed = V, q.kappa = k, q.gamma = gm;
          const sim::TrimResult* seed = trims.empty() ? nullptr : &trims.back();
          trims.push_back(sim::solve_trim(ac, q, {}, seed));
        }
      }
      std::cout << "# " << ac.p.name << " trim grid at V = " << num(V)
                << " m/s, stuck: " << sim::to_string(r.mode);
      if (r.mode != sim::TrimMode::kNominal) std::cout << " lambda_val = " << num(r.stuck_lambda);
      std::cout << "\n" << sim::trim_table(ac, trims);
      return 0;
    }
    if (!v->count()) throw Error("trim: --airspeed is required (or use --grid)");
    r.airspeed = o->airspeed, r.kappa = o->kappa, r.gamma = o->gamma;
    print_yaml(o->aircraft, sim::solve_trim(ac, r));
    return 0;
  });
}

}  // namespace hyperrl::cli
