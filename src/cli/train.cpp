// `hyperrl train [EXPERIMENT.yaml] [--set k=v]... [--resume runs/NAME]`: PPO training on the
// environments the task registry builds (docs/model.md §9 Policies and PPO), then the TorchScript
// export of the final actor as policy.pt in the run directory.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>

#include "commands.h"
#include "env_registry.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/export/metadata.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/trainer.h"
#include "hyperrl/sim/aircraft.h"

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
  on_run(sub, [o] {
    rl::TrainerOptions opts;
    const bool tty = ::isatty(STDOUT_FILENO) != 0;
    opts.progress_line = tty;
    opts.log_iterations = !tty;
    ExperimentConfig cfg;
    std::unique_ptr<rl::Trainer> trainer;
    std::unique_ptr<FolderLock> lock;  // one process per run directory, for the whole run
    if (!o->resume.empty()) {
      if (!o->file.empty()) throw Error("give either an experiment file or --resume, not both");
      cfg = run_experiment(o->resume, o->sets);  // reads only; a missing run creates nothing
      lock = std::make_unique<FolderLock>(o->resume);
      trainer = resume_trainer(o->resume, cfg, opts);
    } else {
      cfg = load_experiment(o->file, o->sets);
      opts.run_dir = cfg.run.out_dir + "/" + cfg.run.name;
      lock = std::make_unique<FolderLock>(opts.run_dir);
      trainer = make_trainer(cfg, opts);
    }
    // Ctrl-C, or SIGTERM (what SLURM sends before it kills a job): finish the current iteration,
    // checkpoint, export, exit with 128 + the signal.
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    trainer->train(o->iterations, [] { return g_signal.load() != 0; });
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const auto& dims = trainer->model()->dims();
    // The flight task records its observation layout, scales and action scaling in the module.
    exporter::ExportMetadata meta =
        cfg.run.task == "flight" ? exporter::flight_metadata(cfg.env, env::load_aircraft(cfg.env))
                                 : exporter::default_metadata(dims);
    meta.source = trainer->run_dir() + "/checkpoint.pt";
    const auto paths =
        exporter::export_policy(*trainer->model(), meta, trainer->run_dir() + "/policy.pt");
    std::cout << "trained " << trainer->num_timesteps()
              << " steps; TorchScript policy: " << paths.module << "\n";
    return g_signal ? 128 + g_signal.load() : 0;
  });
}

}  // namespace hyperrl::cli
