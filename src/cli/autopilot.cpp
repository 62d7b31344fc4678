// `hyperrl autopilot [--env FILE] [--set k=v]...`: the classical autopilot's design as Markdown:
// the linearisation's transfer-function coefficients, the chosen bandwidths, the gains, each
// loop's margins, and its step response on the linear model and the nonlinear simulator against
// the design (docs/autopilot.md is this output with its reading).
#include "hyperrl/env/autopilot.h"

#include <cstdio>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/core/fs.h"

namespace hyperrl::cli {

void add_autopilot_command(CLI::App& app) {
  auto o = std::make_shared<EnvOptions>();
  auto steps = std::make_shared<std::string>();
  auto* sub = app.add_subcommand(
      "autopilot", "Print the classical autopilot's design: linearisation, gains, margins, steps");
  o->add(sub, "unused (the design is deterministic)");
  sub->add_option("--steps", *steps,
                  "also write every loop's step response as CSV (loop,t,linear,nonlinear,design)");
  on_run(sub, [o, steps] {
    std::string csv = "loop,t,linear,nonlinear,design\n";
    const env::EnvConfig cfg = o->load();
    env::Autopilot ap(cfg, env::load_aircraft(cfg), false);
    const env::Linearization& L = ap.linearization();
    const env::AutopilotGains& g = ap.gains();
    const env::AutopilotDesign& d = ap.design();
    std::printf("## Linearisation at the nominal trim (V = %.2f m/s, straight and level)\n\n", L.V);
    std::printf("| coefficient | value |\n|---|---:|\n");
    const std::pair<const char*, double> coeffs[] = {{"a_phi1 (1/s)", L.a_phi1},
                                                     {"a_phi2 (1/s^2 per rad)", L.a_phi2},
                                                     {"a_theta1 (1/s)", L.a_theta1},
                                                     {"a_theta2 (1/s^2)", L.a_theta2},
                                                     {"a_theta3 (1/s^2 per rad)", L.a_theta3},
                                                     {"a_V1 (1/s)", L.a_V1},
                                                     {"a_V2 (m/s^2 per rev/s)", L.a_V2},
                                                     {"df_y/dbeta (m/s^2 per rad)", L.fy_beta}};
    for (const auto& [name, v] : coeffs) std::printf("| %s | %.5g |\n", name, v);
    std::printf("\n## Gains\n\n| gain | value |\n|---|---:|\n");
    const std::pair<const char*, double> gains[] = {{"k_p,phi", g.kp_phi},
                                                    {"k_d,phi", g.kd_phi},
                                                    {"k_p,theta", g.kp_theta},
                                                    {"k_d,theta", g.kd_theta},
                                                    {"K_theta,DC", g.K_theta_dc},
                                                    {"k_p,h", g.kp_h},
                                                    {"k_i,h", g.ki_h},
                                                    {"k_p,V", g.kp_V},
                                                    {"k_i,V", g.ki_V},
                                                    {"k_beta", g.k_beta},
                                                    {"k_r", g.k_r},
                                                    {"k_i,beta", g.ki_beta}};
    for (const auto& [name, v] : gains) std::printf("| %s | %.5g |\n", name, v);
    std::printf(
        "\n## Loops\n\n| loop | design w_n (rad/s) | zeta | crossover (rad/s) | phase margin (deg) "
        "| gain margin (dB) | step | linear vs design | nonlinear vs linear | design poles |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
    struct Row {
      env::ApLoop loop;
      double wn, zeta, amp, seconds;
    };
    const double w_h = d.altitude_wn;
    const double w_l1 = 1.4142135623730951 * L.V / d.l1_m;
    const Row rows[] = {{env::ApLoop::kRoll, d.roll_wn, d.roll_zeta, 0.035, 3},
                        {env::ApLoop::kCrossTrack, w_l1, 0.7071067811865476, 1.0, 15},
                        {env::ApLoop::kPitch, d.pitch_wn, 1.0, 0.0175, 3},
                        {env::ApLoop::kAltitude, w_h, d.altitude_zeta, 0.2, 20},
                        {env::ApLoop::kAirspeed, d.airspeed_wn, d.airspeed_zeta, 0.5, 10},
                        {env::ApLoop::kSideslip, d.dutch_roll_wn, d.dutch_roll_zeta, 0.0175, 5}};
    for (const Row& r : rows) {
      const env::LoopMargins m = env::loop_margins(ap, r.loop);
      const env::StepResponse lin = env::step_response(ap, r.loop, r.amp, r.seconds, true);
      const env::StepResponse non = env::step_response(ap, r.loop, r.amp, r.seconds, false);
      for (std::size_t k = 0; k < lin.t.size(); ++k) {
        char line[160];
        std::snprintf(line, sizeof line, "%s,%.3f,%.6g,%.6g,%.6g\n", env::to_string(r.loop),
                      lin.t[k], lin.y[k], non.y[k], lin.y_design[k]);
        csv += line;
      }
      std::string poles;
      for (const auto& p : env::design_poles(ap, r.loop)) {
        char b[64];
        if (p.imag() < 0) continue;
        std::snprintf(b, sizeof b, p.imag() > 0 ? "%s%.3g ± %.3gi" : "%s%.3g",
                      poles.empty() ? "" : ", ", p.real(), p.imag());
        poles += b;
      }
      std::printf(
          "| %s | %.3g | %.2g | %.3g | %.1f | %.1f | %.3g over %.0f s | %.3f | %.3f | %s |\n",
          env::to_string(r.loop), r.wn, r.zeta, m.crossover_radps, m.phase_margin_deg,
          m.gain_margin_db, r.amp, r.seconds, lin.max_error(lin.y_design), non.max_error(lin.y),
          poles.c_str());
    }
    if (!steps->empty()) write_file_atomic(*steps, csv);
    return 0;
  });
}

}  // namespace hyperrl::cli
