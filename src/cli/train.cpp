// `hyperrl train [EXPERIMENT.yaml] [--set k=v]... [--resume runs/NAME]`: PPO training on the
// environments the task registry builds (docs/model.md §9 Policies and PPO), then the TorchScript
// export of the final actor as policy.pt in the run directory. Launched by torchrun-style tools or
// srun, each process is one rank of a data-parallel world (docs/distributed.md); rank 0 owns the
// run directory and the export.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>

#include "commands.h"
#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/version.h"
#include "hyperrl/export/metadata.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/trainer.h"
#include "hyperrl/rl/world.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/tasks/registry.h"
#include "memory.h"

namespace hyperrl::cli {

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) { g_signal = sig; }
}  // namespace

void add_train_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
    std::string resume;
    int64_t iterations = -1;
    int rank = -1, world_size = -1, master_port = -1;
    std::string master_addr;
    double dist_timeout = -1;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "train", "Train a policy with PPO; without a file, runs the built-in quick experiment");
  sub->add_option("file", o->file,
                  "experiment YAML (default: the embedded experiments/quick.yaml)");
  sub->add_option("--set", o->sets,
                  "override a key: --set ppo.total_timesteps=200000 (repeatable)");
  sub->add_option("--resume", o->resume, "continue the run in this directory from its checkpoint");
  sub->add_option("--iterations", o->iterations,
                  "stop after this many iterations (checkpointed; continue with --resume)");
  const char* dist = "Distributed (default: torchrun's or SLURM's variables)";
  sub->add_option("--world-size", o->world_size, "ranks in the data-parallel world")
      ->group(dist)
      ->check(CLI::Range(1, 1 << 20));
  sub->add_option("--rank", o->rank, "this process's rank, 0 .. world size - 1")->group(dist);
  sub->add_option("--master-addr", o->master_addr, "rank 0's address (default 127.0.0.1)")
      ->group(dist);
  sub->add_option("--master-port", o->master_port, "rank 0's rendezvous port (default 29500)")
      ->group(dist)
      ->check(CLI::Range(1, 65535));
  sub->add_option("--dist-timeout", o->dist_timeout,
                  "seconds a rank may stay silent before the run ends (default 300)")
      ->group(dist)
      ->check(CLI::Range(1.0, 86400.0));
  on_run(sub, [o] {
    rl::TrainerOptions opts;
    // a terminal: one line updated in place; a log file: a line every 10 s; debug: every iteration
    const bool tty = ::isatty(STDOUT_FILENO) != 0;
    using Mode = rl::ProgressStyle::Mode;
    opts.console.mode = globals().log_level == "debug" || globals().log_level == "trace"
                            ? Mode::kEveryIteration
                            : (tty ? Mode::kLine : Mode::kPeriodic);
    // Where this process sits: flags over torchrun's variables over SLURM's.
    rl::WorldSpec spec = rl::world_from_environment();
    if (o->world_size > 0 || o->rank >= 0) {
      if (o->world_size < 0 || o->rank < 0) throw Error("--world-size and --rank go together");
      if (o->rank >= o->world_size)
        throw Error("--rank " + std::to_string(o->rank) + " is not in a world of " +
                    std::to_string(o->world_size));
      spec.size = o->world_size;
      spec.rank = o->rank;
      spec.source = "flags";
    }
    if (!o->master_addr.empty()) spec.master_addr = o->master_addr;
    if (o->master_port > 0) spec.master_port = o->master_port;
    if (o->dist_timeout > 0) spec.timeout_s = o->dist_timeout;
    tasks::ExperimentConfig cfg;
    if (!o->resume.empty()) {
      if (!o->file.empty()) throw Error("give either an experiment file or --resume, not both");
      cfg = tasks::run_experiment(o->resume, o->sets);  // reads only; a missing run creates nothing
    } else {
      cfg = tasks::load_experiment(o->file, o->sets);
    }
    require_memory(training_memory(cfg, spec.size), "training");
    if (spec.size > 1) {
      rl::row_share(cfg.ppo.n_envs, spec.rank, spec.size);  // before anyone waits for anyone
      opts.world = std::make_shared<rl::World>(spec);
      // one world, one configuration: the resolved config (less the per-process thread counts),
      // --iterations and the version, rank 0's against every other's, before anything is built
      tasks::ExperimentConfig same = cfg;
      same.run.threads = same.run.torch_threads = 0;
      opts.world->require_agreement(
          std::string("hyperrl: ") + HYPERRL_VERSION +
              "\niterations: " + std::to_string(o->iterations) + "\n" + config::to_yaml(same),
          "configuration", [](const std::string& a, const std::string& b, int r) {
            const config::Difference d = config::first_difference(a, b);
            return d.key + " is " + d.a + " on rank 0 and " + d.b + " on rank " + std::to_string(r);
          });
      spdlog::info("distributed: {}, {} of ppo.n_envs = {} envs", spec.describe(),
                   cfg.ppo.n_envs / spec.size, cfg.ppo.n_envs);
      if (spec.rank > 0) {  // rank 0 reports for the world
        opts.console.mode = Mode::kQuiet;
        spdlog::set_level(spdlog::level::warn);
      }
    }
    const bool root = spec.rank == 0;
    std::unique_ptr<rl::Trainer> trainer;
    std::unique_ptr<FolderLock> lock;  // one run per run directory (rank 0 holds it for the world)
    if (!o->resume.empty()) {
      if (root) lock = std::make_unique<FolderLock>(o->resume);
      trainer = tasks::resume_trainer(o->resume, cfg, opts);
    } else {
      opts.run_dir = cfg.run.out_dir + "/" + cfg.run.name;
      if (root) lock = std::make_unique<FolderLock>(opts.run_dir);
      trainer = tasks::make_trainer(cfg, opts);
    }
    // Ctrl-C, or SIGTERM (what SLURM sends before it kills a job): finish the current iteration,
    // checkpoint, export, exit with 128 + the signal.
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    trainer->train(o->iterations, [] { return g_signal.load() != 0; });
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (!root) return g_signal ? 128 + g_signal.load() : 0;
    // The task's spec: its observation layout, scales and action scaling go into the module.
    exporter::ExportMetadata meta = exporter::task_metadata(trainer->env_spec());
    meta.source = trainer->run_dir() + "/checkpoint.pt";
    const auto paths =
        exporter::export_policy(*trainer->model(), meta, trainer->run_dir() + "/policy.pt");
    std::cout << "trained " << trainer->num_timesteps()
              << " steps; TorchScript policy: " << paths.module << "\n";
    return g_signal ? 128 + g_signal.load() : 0;
  });
}

}  // namespace hyperrl::cli
