// run.task -> environments: the flight task (FlightVecEnv) or the Pendulum-v1 sanity task.
#include "env_registry.h"

#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/pendulum.h"

namespace hyperrl::cli {

namespace {

rl::TrainEnvs flight_envs(const rl::ExperimentConfig& cfg) {
  rl::TrainEnvs envs;
  env::FlightEnvOptions o;
  o.num_envs = cfg.ppo.n_envs;
  o.episodes = cfg.run.train_set();
  o.threads = cfg.run.threads;
  env::EnvConfig ec = cfg.env;
  ec.mode = "train";
  auto train = std::make_unique<env::FlightVecEnv>(ec, o);
  if (cfg.ppo.eval_every > 0) {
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

rl::TrainEnvs pendulum_envs(const rl::ExperimentConfig& cfg) {
  rl::TrainEnvs envs;
  envs.train = std::make_unique<env::PendulumVecEnv>(
      cfg.ppo.n_envs, static_cast<uint64_t>(cfg.run.seed), cfg.pendulum);
  if (cfg.ppo.eval_every > 0)
    envs.validation = std::make_unique<env::PendulumVecEnv>(
        cfg.eval.episodes, static_cast<uint64_t>(cfg.eval.seed), cfg.pendulum);
  return envs;
}

}  // namespace

rl::TrainEnvs make_train_envs(const rl::ExperimentConfig& cfg) {
  return cfg.run.task == "pendulum" ? pendulum_envs(cfg) : flight_envs(cfg);
}

}  // namespace hyperrl::cli
