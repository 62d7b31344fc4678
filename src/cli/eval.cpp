// `hyperrl eval POLICY... --protocol static,flutter --episodes 1000 --out DIR`: every policy flies
// the identical fixed episode sets; writes per-episode CSV, Table I, Fig. 2 data and worst-case
// traces.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>

#include "commands.h"
#include "env_options.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/eval/metrics.h"
#include "hyperrl/eval/protocol.h"
#include "memory.h"

namespace hyperrl::cli {

namespace {
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}
}  // namespace

void add_eval_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> policies;
    std::string protocols = "static,flutter";
    int64_t episodes = 1000;
    std::string out = "eval";
    EnvOptions env;
    int rows = 1000;
    int threads = 2;
    bool traces = true;
    bool module_forward = false;
    std::string lambda = "observed";
    bool sensitivity = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("eval", "Evaluate policies on identical fixed episode sets (Table I)");
  sub->add_option("policies", o->policies,
                  "run directories, weights files, TorchScript .pt files, or the built-in "
                  "controllers autopilot and autopilot_lambda")
      ->required();
  sub->add_option("--protocol", o->protocols, "comma-separated: static, flutter, nominal")
      ->capture_default_str();
  sub->add_option("--episodes", o->episodes, "episodes per protocol set")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{1}, int64_t{100000000}));
  o->env.add(sub, "seed of the episode sets (default: env.eval_seed)");
  sub->add_option("--out", o->out, "output directory")->capture_default_str();
  sub->add_option("--rows", o->rows, "episodes flown at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sub->add_option(
         "--threads", o->threads,
         "threads: several policies fly side by side, one per thread (else the env's workers)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub->add_flag("!--no-traces", o->traces, "skip the worst-case episode traces");
  sub->add_option("--lambda", o->lambda,
                  "what the policies see of the failure: observed (the true λ) | nominal (λ = 0 "
                  "while the failure acts; `hyperrl report --eval-nominal-lambda` compares) | "
                  "centre (a flutter's λ frozen at its centre λ̄, env.scenario.flutter.observed)")
      ->capture_default_str()
      ->check(CLI::IsMember({"observed", "nominal", "centre"}));
  sub->add_flag("--module-forward", o->module_forward,
                "fly an exported .pt through its TorchScript forward (default: the hand-written "
                "forward of its weights, as its weights file; other modules always use theirs)");
  sub->add_flag("--lambda-sensitivity", o->sensitivity,
                "also measure the mean ‖∂a/∂λ‖ on the states flown (sensitivity.csv; 13x slower)");
  on_run(sub, [o] {
    env::EnvConfig cfg = o->env.load();
    std::vector<env::Protocol> protocols;
    for (const auto& p : split(o->protocols)) protocols.push_back(env::parse_protocol(p));
    if (protocols.empty()) throw Error("eval: --protocol lists no protocol");
    require_memory(eval_memory(static_cast<int64_t>(o->policies.size()),
                               static_cast<int64_t>(protocols.size()), o->episodes, o->rows),
                   "eval");
    if (o->env.seed >= 0) cfg.eval_seed = o->env.seed;  // --seed picks other episode sets
    if (o->lambda == "centre") cfg.scenario.flutter.observed = "centre";

    std::vector<std::unique_ptr<eval::Policy>> policies;
    for (const auto& p : o->policies) {
      if (eval::is_builtin_controller(p) && o->sensitivity)
        throw Error(
            "eval: --lambda-sensitivity perturbs λ within a step, which a stateful "
            "controller such as '" +
            p + "' cannot take; leave it out of that run");
      auto pol = eval::load_policy_or_controller(p, cfg, o->module_forward);
      if (o->lambda == "nominal") pol = eval::with_nominal_lambda(std::move(pol));
      policies.push_back(std::move(pol));
    }
    // a table row and an episodes.csv label per policy: two policies with one label would pool
    for (std::size_t i = 0; i < policies.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (policies[i]->label() == policies[j]->label())
          throw Error("eval: '" + o->policies[j] + "' and '" + o->policies[i] +
                      "' are both labelled '" + policies[i]->label() +
                      "' and their episodes would pool into one row; give them distinct names "
                      "(the label is the run directory's or the file's name)");

    // The outputs are one set (hyperrl::OutputSet): written into a staging folder beside --out and
    // swapped in whole at the end, so a failed or interrupted eval leaves the previous set as it
    // was, and nothing of an older set (a trace, sensitivity.csv) survives a newer one. One eval
    // per folder at a time; checked before minutes of flying, not at the first write.
    namespace fs = std::filesystem;
    OutputSet set(o->out, "eval");
    const fs::path& out = set.staging();
    {
      std::error_code ec;
      fs::create_directories(out / "traces", ec);
      if (ec) throw Error("eval: cannot create " + out.string() + ": " + ec.message());
    }
    // The policies fly side by side, each on one thread with a one-thread env (no hand-off per
    // step), the next policy going to the first thread free; every episode's result is the one a
    // lone run gives (rows are independent of threads), gathered in the policies' order. A policy
    // that calls the BLAS (a TorchScript forward) keeps them in sequence on the env's threads.
    bool side_by_side = policies.size() > 1 && o->threads > 1;
    for (const auto& pol : policies) side_by_side = side_by_side && !pol->calls_blas();
    const int workers =
        side_by_side ? std::min<int>(o->threads, static_cast<int>(policies.size())) : 1;
    const int env_threads = std::max(1, o->threads / workers);
    const bool tty = isatty(fileno(stderr)) && workers == 1;
    std::mutex print;
    struct Flown {
      std::vector<eval::EpisodeRecord> recs;
      std::string sens;  // sensitivity.csv's rows
    };
    std::vector<Flown> flown(policies.size());
    std::vector<std::size_t> order(policies.size());  // the costliest first
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return policies[a]->cost() > policies[b]->cost();
    });
    run_tasks(static_cast<int>(policies.size()), workers, [&](int k) {
      const std::size_t i = order[static_cast<std::size_t>(k)];
      eval::Policy& pol = *policies[i];
      for (env::Protocol proto : protocols) {
        eval::ProtocolOptions po;
        po.episodes = cfg.eval_set(proto, o->episodes);
        po.rows = o->rows;
        po.threads = env_threads;
        const std::string name = pol.label() + " " + env::to_string(proto);
        auto progress = [&](int64_t done, int64_t total) {
          if (tty)
            std::fprintf(stderr, "\r[eval] %-28s %6lld/%lld episodes", name.c_str(),
                         static_cast<long long>(done), static_cast<long long>(total));
        };
        std::vector<eval::EpisodeRecord> recs;
        if (o->sensitivity) {
          eval::LambdaSensitivity probe(pol);
          recs = eval::run_protocol(probe, cfg, po, progress);
          std::ostringstream sens;
          char b[64];
          std::snprintf(b, sizeof b, "%.6g", probe.mean_norm());
          sens << pol.label() << ',' << env::to_string(proto) << ',' << o->lambda << ','
               << probe.states() << ',' << b;
          for (double c : probe.mean_component()) {
            std::snprintf(b, sizeof b, "%.6g", c);
            sens << ',' << b;
          }
          flown[i].sens += sens.str() + "\n";
        } else {
          recs = eval::run_protocol(pol, cfg, po, progress);
        }
        {
          const std::lock_guard<std::mutex> lock(print);
          if (tty) std::fprintf(stderr, "\n");
          std::fprintf(stderr, "[eval] %s: %lld episodes done\n", name.c_str(),
                       static_cast<long long>(recs.size()));
        }
        if (o->traces) {
          const int64_t w = eval::worst_case(recs, pol.label(), env::to_string(proto));
          if (w >= 0) {
            const auto& r = recs[static_cast<std::size_t>(w)];
            eval::write_trace(
                pol, cfg, po.episodes.single(r.index),
                (out / "traces" / (pol.label() + "_" + r.protocol + "_worst.csv")).string());
          }
        }
        auto& all_recs = flown[i].recs;
        all_recs.insert(all_recs.end(), recs.begin(), recs.end());
      }
    });
    std::vector<eval::EpisodeRecord> all;
    std::ostringstream sens;
    sens << "policy,protocol,lambda,states,mean_norm";
    for (int j = 0; j < env::kLamDim; ++j) sens << ",mean_abs_lam" << j;
    sens << "\n";
    for (const Flown& f : flown) {
      all.insert(all.end(), f.recs.begin(), f.recs.end());
      sens << f.sens;
    }
    const auto summary = eval::summarise(all);
    write_file_atomic((out / "episodes.csv").string(), eval::episodes_csv(all));
    write_file_atomic((out / "table1.md").string(), eval::table1_markdown(summary));
    write_file_atomic((out / "table1.csv").string(), eval::table1_csv(summary));
    write_file_atomic((out / "maxpe_by_deflection.csv").string(),
                      eval::deflection_csv(eval::maxpe_by_deflection(all)));
    if (o->sensitivity) write_file_atomic((out / "sensitivity.csv").string(), sens.str());
    // which fixed sets these are: `hyperrl report --validation` refuses a validation set that is
    // one of the reported sets
    std::ostringstream sets;
    sets << "protocol,seed,episodes,lambda\n";
    for (env::Protocol proto : protocols)
      sets << env::to_string(proto) << ',' << cfg.eval_seed << ',' << o->episodes << ','
           << o->lambda << "\n";
    write_file_atomic((out / "sets.csv").string(), sets.str());
    set.commit();
    std::cout << eval::table1_markdown(summary);
    std::cerr << "[eval] wrote " << set.dir().string() << "/{episodes.csv,table1.md,table1.csv,"
              << "maxpe_by_deflection.csv,sets.csv,traces/}\n";
    return 0;
  });
}

}  // namespace hyperrl::cli
