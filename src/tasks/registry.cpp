// run.task -> environments: the flight task (FlightVecEnv) or the Pendulum-v1 sanity task; new
// and resumed Trainers on them.
#include "hyperrl/tasks/registry.h"

#include "hyperrl/core/error.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/pendulum.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/rl/run_dir.h"
#include "hyperrl/rl/world.h"
#include "hyperrl/tasks/embedded.h"

namespace hyperrl::tasks {

namespace {

// This process's rows of the training batch and the episodes they run.
struct TrainShare {
  int num_envs;
  env::EpisodeSet episodes;
  bool validates;  // rank 0 (or a single process) runs the validation set
};

TrainShare train_share(const ExperimentConfig& cfg, const rl::World* world) {
  if (world == nullptr || world->single()) return {cfg.ppo.n_envs, cfg.run.train_set(), true};
  const rl::RowShare s = rl::row_share(cfg.ppo.n_envs, world->rank(), world->size());
  return {static_cast<int>(s.rows), cfg.run.train_set().shard(s.base, s.total), world->rank() == 0};
}

rl::TrainEnvs flight_envs(const ExperimentConfig& cfg, const TrainShare& share) {
  rl::TrainEnvs envs;
  env::FlightEnvOptions o;
  o.num_envs = share.num_envs;
  o.episodes = share.episodes;
  o.threads = cfg.run.threads;
  env::EnvConfig ec = cfg.env;
  ec.mode = "train";
  auto train = std::make_unique<env::FlightVecEnv>(ec, o);
  if (cfg.ppo.eval_every > 0 && share.validates) {
    env::FlightEnvOptions v;
    v.num_envs = cfg.eval.episodes;
    v.episodes = cfg.eval.validation_set();
    v.threads = cfg.run.threads;
    v.primitives = train->primitives();  // reuse the solved trims
    ec.mode = "eval";
    envs.validation = std::make_unique<env::FlightVecEnv>(ec, v);
  }
  envs.train = std::move(train);
  return envs;
}

rl::TrainEnvs pendulum_envs(const ExperimentConfig& cfg, const TrainShare& share) {
  rl::TrainEnvs envs;
  envs.train = std::make_unique<env::PendulumVecEnv>(
      share.num_envs, static_cast<uint64_t>(cfg.run.seed), cfg.pendulum);
  envs.train->set_episodes(share.episodes);
  if (cfg.ppo.eval_every > 0 && share.validates)
    envs.validation = std::make_unique<env::PendulumVecEnv>(
        cfg.eval.episodes, static_cast<uint64_t>(cfg.eval.seed), cfg.pendulum);
  return envs;
}

}  // namespace

env::EnvSpec task_spec(const ExperimentConfig& cfg) {
  if (cfg.run.task == "pendulum") return env::pendulum_spec();
  return env::env_spec(env::flight_task_spec(cfg.env, env::load_aircraft(cfg.env)));
}

rl::TrainEnvs make_train_envs(const ExperimentConfig& cfg, const rl::World* world) {
  const TrainShare share = train_share(cfg, world);
  return cfg.run.task == "pendulum" ? pendulum_envs(cfg, share) : flight_envs(cfg, share);
}

std::unique_ptr<rl::Trainer> make_trainer(const ExperimentConfig& cfg, rl::TrainerOptions opts) {
  rl::TrainEnvs envs = make_train_envs(cfg, opts.world.get());
  return std::make_unique<rl::Trainer>(cfg, config::to_yaml(cfg), std::move(envs), std::move(opts));
}

ExperimentConfig load_experiment(const std::string& file,
                                 const std::vector<std::string>& overrides) {
  if (!file.empty()) return config::load_file<ExperimentConfig>(file, overrides);
  config::Document doc =
      config::Document::parse(embedded_experiment("quick"), "<built-in experiments/quick.yaml>");
  for (const auto& s : overrides) doc.set(s);
  return config::load<ExperimentConfig>(doc);
}

ExperimentConfig run_experiment(const std::string& run_dir,
                                const std::vector<std::string>& overrides) {
  const rl::RunDir dir(run_dir);
  const std::string path = dir.file("checkpoint.pt");
  if (!dir.has("checkpoint.pt"))
    throw CheckpointError("no checkpoint to resume from: " + path + " does not exist");
  const std::string stored_yaml = rl::checkpoint_config_yaml(path);
  config::Document doc = config::Document::parse(stored_yaml, path + " (stored config)");
  // the checkpoint must be this directory's run: one copied in from another run would continue
  // that run's training into this run's progress.csv
  if (dir.has("config.yaml")) {
    const auto mine = config::load_file<ExperimentConfig>(dir.file("config.yaml"));
    const auto stored = config::load<ExperimentConfig>(doc);
    if (mine.run.name != stored.run.name || mine.run.task != stored.run.task ||
        config::to_yaml(mine.model) != config::to_yaml(stored.model))
      throw CheckpointError(path + " is a checkpoint of run '" + stored.run.name + "' (" +
                            stored.run.task + ", " + stored.model.kind + "), but " +
                            dir.file("config.yaml") + " describes run '" + mine.run.name + "' (" +
                            mine.run.task + ", " + mine.model.kind +
                            "): it was copied from another run; resume that run's own directory");
  }
  for (const auto& o : overrides) doc.set(o);
  return config::load<ExperimentConfig>(doc);
}

std::unique_ptr<rl::Trainer> resume_trainer(const std::string& run_dir, const ExperimentConfig& cfg,
                                            rl::TrainerOptions opts) {
  opts.run_dir = run_dir;
  auto t = make_trainer(cfg, std::move(opts));
  t->load_checkpoint(rl::RunDir(run_dir).file("checkpoint.pt"));
  return t;
}

}  // namespace hyperrl::tasks
