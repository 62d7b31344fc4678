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
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <thread>

#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fused.h"
#include "hyperrl/rl/gae.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/rollout.h"
#include "hyperrl/rl/train_state.h"
#include "hyperrl/rl/world.h"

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

// The episodes of one rollout with their steps, as bytes for the world's all-gather.
std::string encode_ended(const std::vector<EndedEpisode>& ended) {
  std::deque<env::EpisodeInfo> infos;
  std::string out;
  const uint64_t n = ended.size();
  out.append(reinterpret_cast<const char*>(&n), sizeof n);
  for (const EndedEpisode& e : ended) {
    out.append(reinterpret_cast<const char*>(&e.step), sizeof e.step);
    infos.push_back(e.info);
  }
  return out + encode_episodes(infos);
}

std::vector<EndedEpisode> decode_ended(const std::string& bytes, int rank) {
  const std::string what = "rank " + std::to_string(rank) + "'s episodes";
  uint64_t n = 0;
  if (bytes.size() < sizeof n) throw Error(what + ": truncated");
  std::memcpy(&n, bytes.data(), sizeof n);
  if (bytes.size() < sizeof n + n * sizeof(int64_t)) throw Error(what + ": truncated");
  std::vector<EndedEpisode> out(n);
  for (uint64_t i = 0; i < n; ++i)
    std::memcpy(&out[i].step, bytes.data() + sizeof n + i * sizeof(int64_t), sizeof(int64_t));
  const std::deque<env::EpisodeInfo> infos =
      decode_episodes(bytes.substr(sizeof n + n * sizeof(int64_t)), what);
  if (infos.size() != n) throw Error(what + ": count mismatch");
  for (uint64_t i = 0; i < n; ++i) out[i].info = infos[i];
  return out;
}

}  // namespace

void configure_threads(const RunConfig& run) {
  static std::once_flag once;
  std::call_once(once, [&] {
    try {
      at::set_num_interop_threads(1);
    } catch (const c10::Error&) {
      // Inter-op threads were fixed earlier in this process; the intra-op count is what matters.
    }
  });
  // ATen's own intra-op pool stays at one thread: its reductions split by the thread count, which
  // would make a result depend on it; the update's threads are the learner's (PpoLearner).
  at::set_num_threads(1);
  const unsigned hw = std::thread::hardware_concurrency();
  spdlog::info("threads: {} env/inference workers, {} update thread(s); {} cores", run.threads,
               run.torch_threads, hw);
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
  ConsoleReport console{ProgressStyle{}, 0};
  RunDir dir;
  TrainEnvs envs;
  std::shared_ptr<World> world;  // a world of one for a single process
  RowShare share;                // this rank's rows of ppo.n_envs
  std::vector<EndedEpisode> ended;
  std::shared_ptr<nn::ActorCriticImpl> model;
  std::unique_ptr<PpoLearner> learner;
  std::unique_ptr<ThreadPool> pool;
  std::unique_ptr<ActorForward> actor;
  std::unique_ptr<RolloutBuffer> buf;
  TrainState st;
  bool resumed = false, files_open = false;
  Clock::time_point t_start = Clock::now();
  int64_t start_timesteps = 0;
  int64_t nonfinite_logged = 0;             // the env's non-finite reset count at the last report
  double update_s = 0, update_world_s = 0;  // this process's updates, and their collectives

  RunParts parts() { return {*model, *learner, *envs.train, *buf}; }
  bool root() const { return world->rank() == 0; }
  bool saving() const { return !opts.run_dir.empty(); }  // the same on every rank

  // Rank 0's parameters on every rank (at the start and after a resume).
  void broadcast_parameters() {
    if (world->single()) return;
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> flat;
    const std::vector<torch::Tensor> params = model->parameters();
    for (const torch::Tensor& p : params) flat.push_back(p.detach().reshape({-1}));
    torch::Tensor all = torch::cat(flat);
    world->broadcast(all, 0, "the parameter broadcast");
    int64_t off = 0;
    for (const torch::Tensor& p : params) {
      p.detach().copy_(all.narrow(0, off, p.numel()).view_as(p));
      off += p.numel();
    }
  }

  // The rollout's episodes into the window, in the order one process stepping all of the world's
  // rows would have seen them: by step, then by row (ranks hold consecutive rows).
  void add_episodes() {
    if (world->single()) {
      for (EndedEpisode& e : ended) st.episodes.add(std::move(e.info));
      return;
    }
    const std::vector<std::string> all =
        world->allgather(encode_ended(ended), "the episode all-gather");
    std::vector<std::vector<EndedEpisode>> per;
    for (int r = 0; r < world->size(); ++r) {
      per.push_back(decode_ended(all[r], r));
      for (EndedEpisode& e : per.back()) e.info.row += r * share.rows;
    }
    std::vector<size_t> at(per.size(), 0);
    for (;;) {
      int best = -1;
      for (int r = 0; r < static_cast<int>(per.size()); ++r)
        if (at[r] < per[r].size() && (best < 0 || per[r][at[r]].step < per[best][at[best]].step))
          best = r;
      if (best < 0) break;
      st.episodes.add(std::move(per[best][at[best]++].info));
    }
  }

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
      nn::squash_actions(model->config().action_squash, a,
                         static_cast<int64_t>(n) * model->dims().act);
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
  m.console = ConsoleReport(m.opts.console, m.cfg.ppo.total_timesteps);
  m.world = m.opts.world ? m.opts.world : std::make_shared<World>();
  m.dir = RunDir(m.root() ? m.opts.run_dir : "");  // rank 0 writes the run directory
  configure_threads(m.cfg.run);
  if (!envs.train) throw Error("trainer: no training environment");
  m.envs = std::move(envs);
  env::VecEnv& env = *m.envs.train;
  m.share = row_share(m.cfg.ppo.n_envs, m.world->rank(), m.world->size());
  if (env.num_envs() != m.share.rows)
    throw Error("ppo.n_envs = " + std::to_string(m.cfg.ppo.n_envs) + " but the environment has " +
                std::to_string(env.num_envs()) + " rows" +
                (m.world->single()
                     ? std::string()
                     : " (this rank's share is " + std::to_string(m.share.rows) + ")"));
  if (!m.world->single() &&
      (env.episodes().row_base != m.share.base || env.episodes().world_rows != m.share.total))
    throw Error("trainer: " + m.world->spec().describe() + " must run rows [" +
                std::to_string(m.share.base) + ", " + std::to_string(m.share.base + m.share.rows) +
                ") of " + std::to_string(m.share.total) + " (EpisodeSet::shard)");
  if (m.cfg.ppo.eval_every <= 0 || !m.root()) m.envs.validation.reset();
  const nn::Dims dims{env.obs_dim(), env.lam_dim(), env.act_dim()};
  // Network initialisation draws from torch's global generator, seeded by the run seed.
  torch::manual_seed(static_cast<uint64_t>(m.cfg.run.seed));
  m.model = nn::make_actor_critic(m.cfg.model, dims);
  m.learner =
      std::make_unique<PpoLearner>(m.model, m.cfg.ppo, m.world, m.share, m.cfg.run.torch_threads);
  m.pool = std::make_unique<ThreadPool>(m.cfg.run.threads);
  m.actor = std::make_unique<ActorForward>(m.model, *m.pool);
  const uint64_t seed = static_cast<uint64_t>(m.cfg.run.seed);
  for (int i = 0; i < env.num_envs(); ++i)
    m.st.row_rng.emplace_back(seed, kSamplingStream + static_cast<uint64_t>(m.share.base + i));
  m.st.shuffle_rng = Rng(seed, kShuffleStream);
  m.buf = std::make_unique<RolloutBuffer>(m.cfg.ppo.n_steps, env);
  env::StepOutputs out;
  out.obs = m.buf->obs_at(0);
  out.lam = m.buf->lam_at(0);
  env.reset(out);
  m.broadcast_parameters();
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
  m.ended.clear();
  const CollectTimes ct = collect_rollout(*m.envs.train, *m.model, *m.actor,
                                          ppo.rollout_inference == "fast", st.row_rng, b, m.ended);
  m.add_episodes();
  st.num_timesteps += b.T * m.share.total;
  if (ppo.reward_scale != 1.0) b.rewards.mul_(static_cast<float>(ppo.reward_scale));
  log.rollout_s = ct.env_s;
  log.inference_s =
      ct.inference_s + evaluate_rollout(*m.model, ppo.gamma, b, m.learner->fused_pass());
  // 2. GAE on the rollout (float32, SB3's order).
  auto t0 = Clock::now();
  const int64_t S = b.T * b.N;
  compute_gae(b.T, b.N, b.rewards.data_ptr<float>(), b.values.data_ptr<float>(), b.dones.data(),
              b.last_values.data_ptr<float>(), ppo.gamma, ppo.gae_lambda,
              b.advantages.data_ptr<float>(), b.returns.data_ptr<float>());
  const RolloutTensors data = b.samples(ppo.caps_temporal > 0.0);
  // a world's explained variance and non-finite count: one all-reduce of sums
  log.nonfinite_resets = m.envs.train->nonfinite_resets();
  if (m.world->single()) {
    log.explained_variance =
        explained_variance(b.values.data_ptr<float>(), b.returns.data_ptr<float>(), S);
  } else {
    double sums[6];
    explained_variance_sums(b.values.data_ptr<float>(), b.returns.data_ptr<float>(), S, sums);
    sums[5] = static_cast<double>(log.nonfinite_resets);
    torch::Tensor t = torch::from_blob(sums, {6}, torch::kFloat64);
    m.world->allreduce_sum(t, "the rollout statistics all-reduce");
    log.explained_variance = explained_variance_from_sums(sums);
    log.nonfinite_resets = static_cast<int64_t>(sums[5]);
  }
  log.gae_s = seconds_since(t0);
  // 3. Update.
  const double progress_remaining =
      1.0 - static_cast<double>(st.num_timesteps) / static_cast<double>(ppo.total_timesteps);
  const UpdateStats u = m.learner->update(
      data, progress_remaining, [&](int64_t n) { return random_permutation(n, st.shuffle_rng); });
  log.update_s = u.seconds;
  m.update_s += u.seconds;
  m.update_world_s += u.world_seconds;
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
  // 5. Validate on the fixed set and keep the best model.
  bool best = false;
  if (m.envs.validation && (st.iteration % ppo.eval_every == 0 || finished())) {
    const double score = m.validate(&log);
    // a non-finite score (a diverged validation episode) never makes the best model
    if (std::isfinite(score) && (std::isnan(st.best_eval) || score > st.best_eval)) {
      best = true;
      st.best_eval = score;
      if (m.dir.enabled()) nn::save_weights(*m.model, m.dir.file("best.weights"));
    }
  }
  m.dir.append_progress(log);
  // 6. Checkpoint on schedule.
  if (m.saving() && ppo.checkpoint_every > 0 && st.iteration % ppo.checkpoint_every == 0)
    save_checkpoint(m.dir.file("checkpoint.pt"));
  m.console.iteration(log, m.nonfinite_logged, best);
  m.nonfinite_logged = log.nonfinite_resets;
  return log;
}

void Trainer::train(int64_t max_iterations, const std::function<bool()>& should_stop) {
  Impl& m = *impl_;
  m.t_start = Clock::now();
  m.start_timesteps = m.st.num_timesteps;
  spdlog::info(
      "training {} ({}, {} parameters) on {} for {} steps: {} envs x {} steps, batch {}, {} "
      "epochs{}",
      m.cfg.run.name, m.model->architecture(), m.model->parameter_count().real, m.cfg.run.task,
      m.cfg.ppo.total_timesteps, m.share.total, m.buf->T, m.cfg.ppo.batch_size, m.cfg.ppo.n_epochs,
      m.world->single()
          ? std::string()
          : "; " + m.world->spec().describe() + ", rows [" + std::to_string(m.share.base) + ", " +
                std::to_string(m.share.base + m.share.rows) + ")");
  if (m.learner->fused()) {
    std::string why;
    if (m.cfg.run.torch_threads > 1 && m.learner->threads() == 1) concurrent_sgemm(&why);
    spdlog::info("update: the fused pass (ppo.fused_update) on {} thread(s){}",
                 m.learner->threads(), why.empty() ? "" : " (" + why + ")");
  } else
    spdlog::info("update: autograd ({})", m.cfg.ppo.fused_update
                                              ? nn::fused_unsupported_reason(*m.model)
                                              : "ppo.fused_update: false");
  int64_t done = 0;
  // a stop asked of any rank stops every rank after the same iteration
  const auto stop = [&] {
    return m.world->any(should_stop && should_stop(), "the stop-signal all-reduce");
  };
  while (!finished() && (max_iterations < 0 || done < max_iterations) && !stop()) {
    iterate();
    ++done;
  }
  m.console.finish(m.st.num_timesteps - m.start_timesteps, seconds_since(m.t_start));
  spdlog::info("{} training episodes; {} ended by a non-finite state", m.st.episodes.total,
               m.envs.train->nonfinite_resets());
  if (!m.world->single())
    spdlog::info(
        "distributed: {:.2f} s of {:.2f} s of updates in the all-reduces ({:.1f} %), {:.2f} s in "
        "all collectives of the {:.2f} s run",
        m.update_world_s, m.update_s, 100.0 * m.update_world_s / std::max(m.update_s, 1e-9),
        m.world->collective_seconds(), seconds_since(m.t_start));
  if (!m.saving()) return;
  m.open_files();
  save_checkpoint(m.opts.run_dir + "/checkpoint.pt");
  if (!m.root()) return;
  nn::save_weights(*m.model, m.dir.file("policy.weights"));
  spdlog::info("run directory {}: config.yaml, progress.csv, checkpoint.pt, policy.weights{}",
               m.dir.path(), m.dir.has("best.weights") ? ", best.weights" : "");
}

std::string Trainer::checkpoint_bytes() const {
  Impl& m = *impl_;
  const std::string mine = rank_state(m.st, m.parts());
  if (m.world->single()) return rl::checkpoint_bytes(m.config_yaml, m.st, m.parts(), {mine});
  const std::vector<std::string> all = m.world->allgather(mine, "the checkpoint gather");
  if (!m.root()) return {};
  return rl::checkpoint_bytes(m.config_yaml, m.st, m.parts(), all);
}

void Trainer::load_checkpoint_bytes(const std::string& bytes, const std::string& what) {
  Impl& m = *impl_;
  rl::load_checkpoint(bytes, what, &m.st, m.parts(), m.world->rank(), m.world->size());
  m.broadcast_parameters();
  m.resumed = true;
  m.nonfinite_logged = m.envs.train->nonfinite_resets();
}

void Trainer::save_checkpoint(const std::string& path) const {
  const std::string bytes = checkpoint_bytes();  // collective in a world
  if (impl_->root()) write_file_atomic(path, bytes);
}

void Trainer::load_checkpoint(const std::string& path) {
  load_checkpoint_bytes(read_file(path, kMaxCheckpointBytes), path);
}

std::shared_ptr<nn::ActorCriticImpl> Trainer::model() const { return impl_->model; }
const LearnerConfig& Trainer::config() const { return impl_->cfg; }
int64_t Trainer::num_timesteps() const { return impl_->st.num_timesteps; }
int64_t Trainer::iteration() const { return impl_->st.iteration; }
int Trainer::learner_threads() const { return impl_->learner->threads(); }
const env::EnvSpec& Trainer::env_spec() const { return impl_->envs.train->spec(); }
const std::string& Trainer::run_dir() const { return impl_->opts.run_dir; }

}  // namespace hyperrl::rl
