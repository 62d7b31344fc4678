// The PPO loop (CleanRL's ppo_continuous_action.py shape; SB3's OnPolicyAlgorithm.collect_rollouts
// and PPO.train semantics): collect n_steps × n_envs with one batched policy forward per step, fold
// the time-limit bootstrap into the rewards, GAE, update, log, validate, checkpoint. Storage and
// collection live in rollout.cpp, the run directory in run_dir.cpp, checkpoints in
// train_state.cpp.
#include "hyperrl/rl/trainer.h"

#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <thread>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/gae.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/rollout.h"
#include "hyperrl/rl/train_state.h"

namespace hyperrl::rl {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Random-stream keys (hyperrl::Rng(seed, stream)); env episodes use streams [0, 2^40).
constexpr uint64_t kSamplingStream = 1ULL << 40;  // + row
constexpr uint64_t kShuffleStream = 1ULL << 41;

}  // namespace

void configure_threads(const RunConfig& run) {
  static std::once_flag once;
  std::call_once(once, [&] {
    at::set_num_threads(run.torch_threads);
    try {
      at::set_num_interop_threads(1);
    } catch (const c10::Error&) {
      // Inter-op threads were fixed earlier in this process; the intra-op count is what matters.
    }
  });
  at::set_num_threads(run.torch_threads);
  const unsigned hw = std::thread::hardware_concurrency();
  spdlog::info(
      "threads: {} env/inference workers, {} torch intra-op thread(s), {} inter-op; {} cores",
      run.threads, at::get_num_threads(), at::get_num_interop_threads(), hw);
  if (hw > 0 &&
      (static_cast<unsigned>(run.threads) > hw || static_cast<unsigned>(run.torch_threads) > hw))
    spdlog::warn(
        "run.threads = {} / run.torch_threads = {} exceed the {} cores: expect oversubscription",
        run.threads, run.torch_threads, hw);
}

struct Trainer::Impl {
  LearnerConfig cfg;
  std::string config_yaml;  // the whole experiment, resolved
  TrainerOptions opts;
  RunDir dir;
  TrainEnvs envs;
  std::shared_ptr<nn::ActorCriticImpl> model;
  std::unique_ptr<PpoLearner> learner;
  std::unique_ptr<ThreadPool> pool;
  std::unique_ptr<ActorForward> actor;
  std::unique_ptr<RolloutBuffer> buf;
  TrainState st;
  bool resumed = false, files_open = false;
  Clock::time_point t_start = Clock::now();
  int64_t start_timesteps = 0;
  int64_t nonfinite_logged = 0;  // the env's non-finite reset count at the last report

  RunParts parts() { return {*model, *learner, *envs.train, *buf}; }

  // Opens the run directory on the first iteration: fresh (config + CSV header) or resumed
  // (config.yaml with the resume's overrides, CSV cut back to the checkpoint's iteration).
  void open_files() {
    if (files_open) return;
    files_open = true;
    if (resumed)
      dir.resume(config_yaml, st.iteration);
    else
      dir.create(config_yaml);
  }

  // Deterministic episodes on the validation set; the means are summed in the order episodes
  // ended. Returns the mean score (higher is better).
  double validate(IterationLog* log) {
    env::VecEnv& v = *envs.validation;
    actor->sync();
    double ret = 0, mpe = 0, maxpe = 0, score = 0;
    const auto policy = [&](const float* o, const float* l, int n, float* a) {
      actor->means(o, l, n, a, true);
    };
    const auto sum = [&](int64_t, const std::vector<env::EpisodeInfo>& ended) {
      for (const env::EpisodeInfo& e : ended) {
        ret += e.ep_return;
        mpe += e.mpe;
        maxpe += e.maxpe;
        score += v.score(e);
      }
    };
    const env::EpisodeSet set = cfg.eval.validation_set();
    env::run_episodes(v, set, policy, sum);
    const double n = static_cast<double>(set.count);
    log->eval_return_mean = ret / n;
    log->eval_mpe_mean = mpe / n;
    log->eval_maxpe_mean = maxpe / n;
    return score / n;
  }
};

Trainer::Trainer(LearnerConfig cfg, std::string config_yaml, TrainEnvs envs, TrainerOptions opts)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = std::move(cfg);
  m.config_yaml = std::move(config_yaml);
  m.opts = std::move(opts);
  m.dir = RunDir(m.opts.run_dir);
  configure_threads(m.cfg.run);
  if (!envs.train) throw Error("trainer: no training environment");
  m.envs = std::move(envs);
  env::VecEnv& env = *m.envs.train;
  if (env.num_envs() != m.cfg.ppo.n_envs)
    throw Error("ppo.n_envs = " + std::to_string(m.cfg.ppo.n_envs) + " but the environment has " +
                std::to_string(env.num_envs()) + " rows");
  if (m.cfg.ppo.eval_every <= 0) m.envs.validation.reset();
  const nn::Dims dims{env.obs_dim(), env.lam_dim(), env.act_dim()};
  // Network initialisation draws from torch's global generator, seeded by the run seed.
  torch::manual_seed(static_cast<uint64_t>(m.cfg.run.seed));
  m.model = nn::make_actor_critic(m.cfg.model, dims);
  m.learner = std::make_unique<PpoLearner>(m.model, m.cfg.ppo);
  m.pool = std::make_unique<ThreadPool>(m.cfg.run.threads);
  m.actor = std::make_unique<ActorForward>(m.model, *m.pool);
  const uint64_t seed = static_cast<uint64_t>(m.cfg.run.seed);
  for (int i = 0; i < env.num_envs(); ++i) m.st.row_rng.emplace_back(seed, kSamplingStream + i);
  m.st.shuffle_rng = Rng(seed, kShuffleStream);
  m.buf = std::make_unique<RolloutBuffer>(m.cfg.ppo.n_steps, env);
  env::StepOutputs out;
  out.obs = m.buf->obs_at(0);
  out.lam = m.buf->lam_at(0);
  env.reset(out);
}

Trainer::~Trainer() = default;

bool Trainer::finished() const { return impl_->st.num_timesteps >= impl_->cfg.ppo.total_timesteps; }

IterationLog Trainer::iterate() {
  Impl& m = *impl_;
  const PpoConfig& ppo = m.cfg.ppo;
  RolloutBuffer& b = *m.buf;
  TrainState& st = m.st;
  m.open_files();
  IterationLog log;
  // 1. Collect a rollout, then the batched value pass and the time-limit bootstrap.
  const CollectTimes ct =
      collect_rollout(*m.envs.train, *m.model, *m.actor, ppo.rollout_inference == "fast",
                      st.row_rng, b, st.episodes);
  st.num_timesteps += b.T * b.N;
  if (ppo.reward_scale != 1.0) b.rewards.mul_(static_cast<float>(ppo.reward_scale));
  log.rollout_s = ct.env_s;
  log.inference_s = ct.inference_s + evaluate_rollout(*m.model, ppo.gamma, b);
  // 2. GAE on the rollout (float32, SB3's order).
  auto t0 = Clock::now();
  const int64_t S = b.T * b.N;
  compute_gae(b.T, b.N, b.rewards.data_ptr<float>(), b.values.data_ptr<float>(), b.dones.data(),
              b.last_values.data_ptr<float>(), ppo.gamma, ppo.gae_lambda,
              b.advantages.data_ptr<float>(), b.returns.data_ptr<float>());
  const RolloutTensors data = b.samples();
  log.explained_variance =
      explained_variance(b.values.data_ptr<float>(), b.returns.data_ptr<float>(), S);
  log.gae_s = seconds_since(t0);
  // 3. Update.
  const double progress_remaining =
      1.0 - static_cast<double>(st.num_timesteps) / static_cast<double>(ppo.total_timesteps);
  const UpdateStats u = m.learner->update(
      data, progress_remaining, [&](int64_t n) { return random_permutation(n, st.shuffle_rng); });
  log.update_s = u.seconds;
  // A non-finite parameter ends the run here, before anything of this iteration is written: the
  // last checkpoint and best.weights stay those of the last finite network.
  for (const torch::Tensor& p : m.model->parameters())
    if (!torch::isfinite(p).all().item<bool>())
      throw Error("training diverged at iteration " + std::to_string(st.iteration + 1) +
                  ": non-finite parameters after the PPO update (loss " + std::to_string(u.loss) +
                  "); nothing of this iteration was saved, the last checkpoint is intact. Lower "
                  "ppo.lr, ppo.ent_coef or ppo.max_grad_norm and train again, or --resume");
  b.carry_last();
  ++st.iteration;
  // 4. Log.
  log.iteration = st.iteration;
  log.total_timesteps = st.num_timesteps;
  log.time_elapsed = seconds_since(m.t_start);
  log.fps =
      static_cast<double>(st.num_timesteps - m.start_timesteps) / std::max(log.time_elapsed, 1e-9);
  st.episodes.fill(&log);
  log.policy_gradient_loss = u.policy_gradient_loss;
  log.value_loss = u.value_loss;
  log.entropy_loss = u.entropy_loss;
  log.approx_kl = u.approx_kl;
  log.clip_fraction = u.clip_fraction;
  log.loss = u.loss;
  log.std = u.std;
  log.learning_rate = u.learning_rate;
  log.n_updates = u.n_updates;
  log.eval_return_mean = log.eval_mpe_mean = log.eval_maxpe_mean = kNaN;
  log.nonfinite_resets = m.envs.train->nonfinite_resets();
  // 5. Validate on the fixed set and keep the best model.
  if (m.envs.validation && (st.iteration % ppo.eval_every == 0 || finished())) {
    const double score = m.validate(&log);
    // a non-finite score (a diverged validation episode) never makes the best model
    if (std::isfinite(score) && (std::isnan(st.best_eval) || score > st.best_eval)) {
      st.best_eval = score;
      if (m.dir.enabled()) nn::save_weights(*m.model, m.dir.file("best.weights"));
    }
  }
  m.dir.append_progress(log);
  // 6. Checkpoint on schedule.
  if (m.dir.enabled() && ppo.checkpoint_every > 0 && st.iteration % ppo.checkpoint_every == 0)
    save_checkpoint(m.dir.file("checkpoint.pt"));
  report_progress(log, ppo.total_timesteps, m.nonfinite_logged,
                  {m.opts.progress_line, m.opts.log_iterations});
  m.nonfinite_logged = log.nonfinite_resets;
  return log;
}

void Trainer::train(int64_t max_iterations, const std::function<bool()>& should_stop) {
  Impl& m = *impl_;
  m.t_start = Clock::now();
  m.start_timesteps = m.st.num_timesteps;
  spdlog::info(
      "training {} ({}, {} parameters) on {} for {} steps: {} envs x {} steps, batch {}, {} epochs",
      m.cfg.run.name, m.model->architecture(), m.model->parameter_count().real, m.cfg.run.task,
      m.cfg.ppo.total_timesteps, m.buf->N, m.buf->T, m.cfg.ppo.batch_size, m.cfg.ppo.n_epochs);
  int64_t done = 0;
  while (!finished() && (max_iterations < 0 || done < max_iterations) &&
         !(should_stop && should_stop())) {
    iterate();
    ++done;
  }
  if (m.opts.progress_line) std::printf("\n");
  spdlog::info("{} training episodes; {} ended by a non-finite state", m.st.episodes.total,
               m.envs.train->nonfinite_resets());
  if (!m.dir.enabled()) return;
  m.open_files();
  save_checkpoint(m.dir.file("checkpoint.pt"));
  nn::save_weights(*m.model, m.dir.file("policy.weights"));
  spdlog::info("run directory {}: checkpoint.pt, policy.weights{}", m.dir.path(),
               m.dir.has("best.weights") ? ", best.weights" : "");
}

std::string Trainer::checkpoint_bytes() const {
  return rl::checkpoint_bytes(impl_->config_yaml, impl_->st, impl_->parts());
}

void Trainer::load_checkpoint_bytes(const std::string& bytes, const std::string& what) {
  rl::load_checkpoint(bytes, what, &impl_->st, impl_->parts());
  impl_->resumed = true;
  impl_->nonfinite_logged = impl_->envs.train->nonfinite_resets();
}

void Trainer::save_checkpoint(const std::string& path) const {
  write_file_atomic(path, checkpoint_bytes());
}

void Trainer::load_checkpoint(const std::string& path) {
  load_checkpoint_bytes(read_file(path), path);
}

std::shared_ptr<nn::ActorCriticImpl> Trainer::model() const { return impl_->model; }
const LearnerConfig& Trainer::config() const { return impl_->cfg; }
int64_t Trainer::num_timesteps() const { return impl_->st.num_timesteps; }
int64_t Trainer::iteration() const { return impl_->st.iteration; }
const std::string& Trainer::run_dir() const { return impl_->opts.run_dir; }

}  // namespace hyperrl::rl
