// `hyperrl turbulence`: a Dryden gust time series (MIL-F-8785C low altitude, exactly discretised;
// docs/model.md §3 Atmosphere) written as CSV, so users can check their turbulence settings.
#include <cstdio>
#include <vector>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/env/dryden.h"
#include "hyperrl/env/env_config.h"

namespace hyperrl::cli {

void add_turbulence_command(CLI::App& app) {
  struct Opts {
    double seconds = 600.0;
    std::string out = "gusts.csv";
    EnvOptions env;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("turbulence", "Write a Dryden gust time series (body axes) as CSV");
  // a day of gusts at Δt = 0.04 s is 2.2 M rows (≈ 90 MB of CSV); beyond that a typo fills the disk
  sub->add_option("--seconds", o->seconds, "Length of the series, s (at most one day)")
      ->capture_default_str()
      ->check(CLI::Range(0.04, 86400.0));
  sub->add_option("--out", o->out, "Output CSV (t_s,u_mps,v_mps,w_mps)")->capture_default_str();
  o->env.add(sub, "seed of the gust series (default: 1)");
  on_run(sub, [o]() -> int {
    const env::EnvConfig cfg = o->env.load();
    const uint64_t seed = o->env.seed >= 0 ? static_cast<uint64_t>(o->env.seed) : 1;
    if (!(o->seconds > 0)) throw Error("--seconds must be > 0");
    const int64_t steps = static_cast<int64_t>(o->seconds / cfg.dt);
    const env::DrydenSeries series = env::dryden_series(cfg, seed, steps);
    const env::DrydenDiscrete& d = series.filter;
    std::string text = "t_s,u_mps,v_mps,w_mps\n";
    char line[128];
    for (int64_t k = 0; k < series.samples(); ++k) {
      const double* g = &series.gust[static_cast<std::size_t>(k) * 3];
      std::snprintf(line, sizeof line, "%.4f,%.9g,%.9g,%.9g\n", k * cfg.dt, g[0], g[1], g[2]);
      text += line;
    }
    write_file_atomic(o->out, text);
    std::printf(
        "wrote %s: %lld samples at dt = %g s; sigma_u = sigma_v = %.3f m/s, sigma_w = %.3f m/s, "
        "L_u = L_v = %.1f m, L_w = %.1f m, V = %.1f m/s\n",
        o->out.c_str(), static_cast<long long>(steps + 1), cfg.dt, d.scales.sigma_u,
        d.scales.sigma_w, d.scales.L_u, d.scales.L_w, d.V);
    return 0;
  });
}

}  // namespace hyperrl::cli
