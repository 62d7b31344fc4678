// `hyperrl bench`: throughput numbers (not timed tests). This file owns the `bench` parent command
// and `bench sim`: aircraft-steps/s of the full batched RK4 step (median of several trials).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/sim/batch.h"
#include "hyperrl/sim/trim.h"

namespace hyperrl::cli {

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

CLI::App* bench_command(CLI::App& app) {
  for (CLI::App* s : app.get_subcommands([](CLI::App* a) { return a->get_name() == "bench"; }))
    return s;
  auto* b = app.add_subcommand("bench", "Throughput benchmarks (numbers, not tests)");
  b->require_subcommand(1);
  // every figure names the BLAS it was measured with
  b->parse_complete_callback([] { std::printf("BLAS: %s\n", describe_blas().c_str()); });
  return b;
}

void add_bench_sim_command(CLI::App& app) {
  struct Opts {
    std::string aircraft = "configs/aircraft/cz150_surrogate.yaml";
    int envs = 4096, threads = 1, trials = 5;
    long steps = 0;
    bool delay = false, no_outputs = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = bench_command(app)->add_subcommand(
      "sim", "Aircraft-steps/s of the batched RK4 dynamics step (full 17-state model)");
  sub->add_option("--aircraft", o->aircraft, "aircraft YAML")->capture_default_str();
  sub->add_option("--envs", o->envs, "aircraft in the batch (N)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "worker threads (the caller is one of them)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--steps", o->steps, "steps per trial (default: about 2 M aircraft-steps)");
  sub->add_option("--trials", o->trials, "timed trials; the median is reported")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_flag("--delay", o->delay, "two-piece step with a control delay (twice the work)");
  sub->add_flag("--no-outputs", o->no_outputs,
                "skip the post-step outputs (air data, specific force, inertial velocity)");
  on_run(sub, [o] {
    const sim::Aircraft ac = sim::load_aircraft(o->aircraft);
    // every row at its level trim with small seeded offsets, trim command held
    sim::TrimRequest req;
    req.airspeed = ac.p.V_nom;
    const sim::TrimResult trim = sim::solve_trim(ac, req);
    const std::size_t n = static_cast<std::size_t>(o->envs);
    sim::BatchSim batch(ac, n, {0.04, o->delay, !o->no_outputs});
    Rng rng(1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      sim::StateVector x = trim.x;
      x[sim::kU] += rng.uniform(-0.5, 0.5);
      x[sim::kPhi] += rng.uniform(-0.05, 0.05);
      x[sim::kQ] += rng.uniform(-0.05, 0.05);
      batch.set_state(i, x);
      batch.set_command(i, trim.cmd);
      batch.delay[i] = 0.04 * rng.uniform();
    }
    ThreadPool pool(o->threads);
    const long steps = o->steps > 0 ? o->steps : std::max<long>(20, 2000000 / o->envs);
    for (long s = 0; s < std::min<long>(steps, 50); ++s) batch.step(&pool);  // warm-up
    // wall-clock rate per trial, plus process CPU time (all threads) to spot a contended machine
    auto cpu_seconds = [] {
      timespec ts;
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
      return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
    };
    std::vector<double> rates, cpu_rates;
    for (int t = 0; t < o->trials; ++t) {
      const double c0 = cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      for (long s = 0; s < steps; ++s) batch.step(&pool);
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(double(n) * double(steps) / sec);
      cpu_rates.push_back(double(n) * double(steps) / (cpu_seconds() - c0));
    }
    std::size_t bad = 0;
    for (std::size_t i = 0; i < n; ++i) bad += batch.nonfinite[i];
    const double rate = median(rates);
    std::printf(
        "bench sim: %s, N = %zu (padded %zu), threads = %d, delay = %s, outputs = %s, "
        "%ld steps x %d trials\n",
        ac.p.name.c_str(), n, batch.padded_rows(), o->threads, o->delay ? "on" : "off",
        o->no_outputs ? "off" : "on", steps, o->trials);
    std::printf("trials [M aircraft-steps/s]:");
    for (double r : rates) std::printf(" %.2f", r / 1e6);
    const double cpu_median = median(cpu_rates);
    std::printf("\naircraft-steps/s (median): %.4g  (%.1f ns per aircraft-step per thread)\n", rate,
                1e9 * o->threads / rate);
    std::printf(
        "aircraft-steps per CPU-second (median): %.4g  (%.1f ns of CPU per aircraft-step)\n",
        cpu_median, 1e9 / cpu_median);
    if (bad) std::printf("warning: %zu rows non-finite at the end\n", bad);
    return 0;
  });
}

}  // namespace hyperrl::cli
