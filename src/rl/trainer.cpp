// The PPO loop (CleanRL's ppo_continuous_action.py shape; SB3's OnPolicyAlgorithm.collect_rollouts
// and PPO.train semantics): collect n_steps × n_envs with one batched policy forward per step, fold
// the time-limit bootstrap into the rewards, GAE, update, log, evaluate, checkpoint.
#include "hyperrl/rl/trainer.h"

#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/pendulum.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fast_actor.h"
#include "hyperrl/rl/gae.h"
#include "hyperrl/rl/ppo.h"

namespace hyperrl::rl {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kCheckpointFormat = "hyperrl-checkpoint-1";
constexpr size_t kStatsWindow = 100;  // SB3's stats_window_size
constexpr int64_t kEvalChunk = 8192;  // rows per batched evaluation pass

// Random-stream keys (hyperrl::Rng(seed, stream)); env episodes use streams [0, 2^40).
constexpr uint64_t kSamplingStream = 1ULL << 40;  // + row
constexpr uint64_t kShuffleStream = 1ULL << 41;

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

void make_dirs(const std::string& path) {
  std::string cur;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST)
      throw Error("cannot create folder " + cur + ": " + std::strerror(errno));
  }
}

torch::Tensor bytes_tensor(const std::string& s) {
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensor_bytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()),
                     static_cast<size_t>(c.numel()));
}

// The CSV columns of progress.csv, in order (SB3 keys first, then ours).
const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> cols = {"time/iterations",
                                                "time/total_timesteps",
                                                "time/fps",
                                                "time/time_elapsed",
                                                "rollout/ep_rew_mean",
                                                "rollout/ep_len_mean",
                                                "rollout/mpe_mean",
                                                "rollout/maxpe_mean",
                                                "rollout/termination_rate",
                                                "train/policy_gradient_loss",
                                                "train/value_loss",
                                                "train/entropy_loss",
                                                "train/approx_kl",
                                                "train/clip_fraction",
                                                "train/loss",
                                                "train/explained_variance",
                                                "train/std",
                                                "train/learning_rate",
                                                "train/n_updates",
                                                "timing/rollout_s",
                                                "timing/inference_s",
                                                "timing/gae_s",
                                                "timing/update_s",
                                                "eval/return_mean",
                                                "eval/mpe_mean",
                                                "eval/maxpe_mean"};
  return cols;
}

std::string fmt_num(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string csv_row(const IterationLog& l) {
  const double vals[] = {static_cast<double>(l.iteration),
                         static_cast<double>(l.total_timesteps),
                         l.fps,
                         l.time_elapsed,
                         l.ep_rew_mean,
                         l.ep_len_mean,
                         l.mpe_mean,
                         l.maxpe_mean,
                         l.termination_rate,
                         l.policy_gradient_loss,
                         l.value_loss,
                         l.entropy_loss,
                         l.approx_kl,
                         l.clip_fraction,
                         l.loss,
                         l.explained_variance,
                         l.std,
                         l.learning_rate,
                         static_cast<double>(l.n_updates),
                         l.rollout_s,
                         l.inference_s,
                         l.gae_s,
                         l.update_s,
                         l.eval_return_mean,
                         l.eval_mpe_mean,
                         l.eval_maxpe_mean};
  std::string s;
  for (size_t i = 0; i < sizeof vals / sizeof vals[0]; ++i) {
    if (i) s += ',';
    s += fmt_num(vals[i]);
  }
  return s;
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

}  // namespace

std::unique_ptr<env::VecEnv> make_env(const ExperimentConfig& cfg) {
  if (cfg.run.task == "pendulum")
    return std::make_unique<env::PendulumVecEnv>(cfg.ppo.n_envs,
                                                 static_cast<uint64_t>(cfg.run.seed), cfg.pendulum);
  env::FlightEnvOptions o;
  o.num_envs = cfg.ppo.n_envs;
  o.episodes = cfg.run.train_set();
  o.threads = cfg.run.threads;
  env::EnvConfig ec = cfg.env;
  ec.mode = "train";
  return std::make_unique<env::FlightVecEnv>(ec, o);
}

// The fixed validation set: a separate env, one episode per row, keyed by eval.seed.
static std::unique_ptr<env::VecEnv> make_eval_env(const ExperimentConfig& cfg,
                                                  const env::VecEnv& train) {
  if (cfg.run.task == "pendulum")
    return std::make_unique<env::PendulumVecEnv>(
        cfg.eval.episodes, static_cast<uint64_t>(cfg.eval.seed), cfg.pendulum);
  const auto* flight = dynamic_cast<const env::FlightVecEnv*>(&train);
  env::FlightEnvOptions o;
  o.num_envs = cfg.eval.episodes;
  o.episodes = cfg.eval.validation_set();
  o.threads = cfg.run.threads;
  if (flight) o.primitives = flight->primitives();  // reuse the solved trims
  env::EnvConfig ec = cfg.env;
  ec.mode = "eval";
  return std::make_unique<env::FlightVecEnv>(ec, o);
}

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

// Loads a checkpoint archive and checks its format tag; c10::Error passes to the caller.
static void open_checkpoint(torch::serialize::InputArchive& ar, const std::string& bytes,
                            const std::string& what) {
  ar.load_from(bytes.data(), bytes.size());
  c10::IValue v;
  ar.read("format", v);
  if (!v.isString() || v.toStringRef() != kCheckpointFormat)
    throw CheckpointError(what + ": not a hyperrl checkpoint (format mismatch)");
}

ExperimentConfig checkpoint_config(const std::string& checkpoint_path,
                                   const std::vector<std::string>& overrides) {
  const std::string bytes = read_file(checkpoint_path);
  std::string yaml;
  try {
    torch::serialize::InputArchive ar;
    open_checkpoint(ar, bytes, checkpoint_path);
    c10::IValue v;
    ar.read("config", v);
    yaml = v.toStringRef();
  } catch (const c10::Error& e) {
    throw CheckpointError(checkpoint_path + ": unreadable checkpoint (" +
                          e.what_without_backtrace() + ")");
  }
  config::Document doc = config::Document::parse(yaml, checkpoint_path + " (stored config)");
  for (const auto& o : overrides) doc.set(o);
  return config::load<ExperimentConfig>(doc);
}

struct Trainer::Impl {
  ExperimentConfig cfg;
  TrainerOptions opts;
  std::unique_ptr<env::VecEnv> env;
  std::unique_ptr<env::VecEnv> eval_env;
  std::shared_ptr<nn::ActorCriticImpl> model;
  std::unique_ptr<PpoLearner> learner;
  std::unique_ptr<ThreadPool> pool;
  std::vector<nn::FastActor> fast;  // one per worker
  std::vector<Rng> row_rng;         // [N] action-noise streams
  Rng shuffle_rng;                  // minibatch permutations

  int64_t N = 0, T = 0, od = 0, ld = 0, ad = 0;
  // Rollout storage, allocated once. obs/lam hold T + 1 steps: row t is the input of step t.
  torch::Tensor obs, lam, actions, rewards, log_prob, values, advantages, returns, last_values;
  std::vector<uint8_t> terminated, truncated, dones;  // [T, N]
  std::vector<float> final_obs, final_lam;            // [N, ·] scratch for ended rows
  std::vector<int64_t> boot_idx;                      // flat (t, i) of truncated steps
  std::vector<float> boot_obs, boot_lam;              // their final observations

  // Counters and statistics.
  int64_t num_timesteps = 0, iteration = 0, episodes = 0;
  double best_eval = kNaN;
  std::deque<env::EpisodeInfo> ep_window;
  bool resumed = false, files_open = false;
  Clock::time_point t_start = Clock::now();
  int64_t start_timesteps = 0;
  IterationLog last_eval;

  void allocate() {
    N = env->num_envs();
    T = cfg.ppo.n_steps;
    od = env->obs_dim();
    ld = env->lam_dim();
    ad = env->act_dim();
    obs = torch::zeros({T + 1, N, od});
    if (ld > 0) lam = torch::zeros({T + 1, N, ld});
    actions = torch::zeros({T, N, ad});
    rewards = torch::zeros({T, N});
    log_prob = torch::zeros({T * N});
    values = torch::zeros({T * N});
    advantages = torch::zeros({T * N});
    returns = torch::zeros({T * N});
    last_values = torch::zeros({N});
    terminated.assign(T * N, 0);
    truncated.assign(T * N, 0);
    dones.assign(T * N, 0);
    final_obs.assign(N * od, 0.f);
    final_lam.assign(N * std::max<int64_t>(ld, 1), 0.f);
  }

  float* obs_at(int64_t t) { return obs.data_ptr<float>() + t * N * od; }
  float* lam_at(int64_t t) { return ld > 0 ? lam.data_ptr<float>() + t * N * ld : nullptr; }
  torch::Tensor lam_or_none(const torch::Tensor& t) const { return ld > 0 ? t : torch::Tensor(); }

  // Deterministic action means of `rows` rows into `mean` (fast or torch forward).
  void actor_means(const float* o, const float* l, int64_t rows, float* mean, bool use_fast) {
    if (use_fast) {
      pool->parallel_for(static_cast<size_t>(rows), [&](int w, size_t b, size_t e) {
        if (e > b)
          fast[w].forward(o + b * od, l ? l + b * ld : nullptr, static_cast<int>(e - b),
                          mean + b * ad);
      });
      return;
    }
    c10::InferenceMode guard;
    const torch::Tensor to = torch::from_blob(const_cast<float*>(o), {rows, od});
    const torch::Tensor tl =
        l ? torch::from_blob(const_cast<float*>(l), {rows, ld}) : torch::Tensor();
    const torch::Tensor m = model->action_mean(to, tl).contiguous();
    std::memcpy(mean, m.data_ptr<float>(), sizeof(float) * rows * ad);
  }

  // Collects one rollout of T steps; returns {rollout_s, inference_s}.
  std::pair<double, double> collect() {
    double t_env = 0, t_inf = 0;
    const bool use_fast = cfg.ppo.rollout_inference == "fast";
    if (use_fast) {
      fast[0].set_weights(model->actor_snapshot());
      for (size_t w = 1; w < fast.size(); ++w) fast[w] = fast[0];
    }
    std::vector<float> stdv(ad);
    {
      torch::NoGradGuard ng;
      const torch::Tensor s = torch::exp(model->log_std.detach()).contiguous();
      for (int64_t k = 0; k < ad; ++k) stdv[k] = s.data_ptr<float>()[k];
    }
    boot_idx.clear();
    boot_obs.clear();
    boot_lam.clear();
    float* act = actions.data_ptr<float>();
    float* rew = rewards.data_ptr<float>();
    for (int64_t t = 0; t < T; ++t) {
      // Policy: one batched forward, then a Gaussian sample per row from the row's own stream.
      auto t0 = Clock::now();
      float* a_t = act + t * N * ad;
      actor_means(obs_at(t), lam_at(t), N, a_t, use_fast);
      pool->parallel_for(static_cast<size_t>(N), [&](int, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i)
          for (int64_t k = 0; k < ad; ++k)
            a_t[i * ad + k] += stdv[k] * static_cast<float>(row_rng[i].normal());
      });
      t_inf += seconds_since(t0);
      // Environment step: it writes the next row of the storage directly.
      t0 = Clock::now();
      env::StepOutputs out;
      out.obs = obs_at(t + 1);
      out.lam = lam_at(t + 1);
      out.reward = rew + t * N;
      out.terminated = terminated.data() + t * N;
      out.truncated = truncated.data() + t * N;
      out.final_obs = final_obs.data();
      out.final_lam = ld > 0 ? final_lam.data() : nullptr;
      env->step(a_t, out);
      for (int64_t i = 0; i < N; ++i) {
        const int64_t k = t * N + i;
        dones[k] = (terminated[k] || truncated[k]) ? 1 : 0;
        // Truncated (and not terminated): bootstrap from the final observation later.
        if (truncated[k] && !terminated[k]) {
          boot_idx.push_back(k);
          boot_obs.insert(boot_obs.end(), final_obs.begin() + i * od,
                          final_obs.begin() + (i + 1) * od);
          if (ld > 0)
            boot_lam.insert(boot_lam.end(), final_lam.begin() + i * ld,
                            final_lam.begin() + (i + 1) * ld);
        }
      }
      for (auto& info : env->take_finished()) {
        ++episodes;
        ep_window.push_back(std::move(info));
        if (ep_window.size() > kStatsWindow) ep_window.pop_front();
      }
      t_env += seconds_since(t0);
    }
    num_timesteps += T * N;
    return {t_env, t_inf};
  }

  // Batched torch pass over the rollout: old log-probs and values, last values, bootstrap values.
  double evaluate_rollout() {
    const auto t0 = Clock::now();
    torch::NoGradGuard ng;
    const int64_t S = T * N;
    const torch::Tensor o = obs.narrow(0, 0, T).reshape({S, od});
    const torch::Tensor l = ld > 0 ? lam.narrow(0, 0, T).reshape({S, ld}) : torch::Tensor();
    const torch::Tensor a = actions.reshape({S, ad});
    for (int64_t c0 = 0; c0 < S; c0 += kEvalChunk) {
      const int64_t len = std::min(kEvalChunk, S - c0);
      const nn::Evaluation ev =
          model->evaluate(o.narrow(0, c0, len), ld > 0 ? l.narrow(0, c0, len) : torch::Tensor(),
                          a.narrow(0, c0, len));
      log_prob.narrow(0, c0, len).copy_(ev.log_prob.reshape({len}));
      values.narrow(0, c0, len).copy_(ev.value.reshape({len}));
    }
    last_values.copy_(model->value(obs[T], ld > 0 ? lam[T] : torch::Tensor()).reshape({N}));
    // Time-limit bootstrap (SB3): reward += γ V(final_obs), in float32.
    if (!boot_idx.empty()) {
      const int64_t B = static_cast<int64_t>(boot_idx.size());
      const torch::Tensor bo = torch::from_blob(boot_obs.data(), {B, od});
      const torch::Tensor bl =
          ld > 0 ? torch::from_blob(boot_lam.data(), {B, ld}) : torch::Tensor();
      const torch::Tensor bv = model->value(bo, bl).reshape({B}).contiguous();
      add_time_limit_bootstrap(rewards.data_ptr<float>(), boot_idx.data(), bv.data_ptr<float>(), B,
                               cfg.ppo.gamma);
    }
    return seconds_since(t0);
  }

  // Deterministic episodes on the fixed evaluation set: the first episode of every row.
  void evaluate_fixed_set(IterationLog* log) {
    if (!eval_env) return;
    const int64_t n = eval_env->num_envs();
    std::vector<float> o(n * eval_env->obs_dim()), l(n * std::max(1, eval_env->lam_dim()));
    std::vector<float> a(n * eval_env->act_dim()), r(n);
    std::vector<uint8_t> te(n), tr(n);
    env::StepOutputs out;
    out.obs = o.data();
    out.lam = eval_env->lam_dim() > 0 ? l.data() : nullptr;
    out.reward = r.data();
    out.terminated = te.data();
    out.truncated = tr.data();
    eval_env->reset(out);
    std::vector<bool> done(n, false);
    int64_t remaining = n;
    double ret = 0, mpe = 0, maxpe = 0;
    fast[0].set_weights(model->actor_snapshot());
    for (size_t w = 1; w < fast.size(); ++w) fast[w] = fast[0];
    while (remaining > 0) {
      actor_means(o.data(), out.lam, n, a.data(), true);
      eval_env->step(a.data(), out);
      for (const auto& info : eval_env->take_finished()) {
        if (info.row < 0 || info.row >= n || done[info.row]) continue;
        done[info.row] = true;
        --remaining;
        ret += info.ep_return;
        mpe += info.mpe;
        maxpe += info.maxpe;
      }
    }
    log->eval_return_mean = ret / n;
    log->eval_mpe_mean = cfg.run.task == "flight" ? mpe / n : kNaN;
    log->eval_maxpe_mean = cfg.run.task == "flight" ? maxpe / n : kNaN;
  }

  // Higher is better: −MaxPE on the flight task, the return on tasks without a path.
  double eval_score(const IterationLog& l) const {
    return cfg.run.task == "flight" ? -l.eval_maxpe_mean : l.eval_return_mean;
  }

  void fill_episode_stats(IterationLog* l) const {
    if (ep_window.empty()) {
      l->ep_rew_mean = l->ep_len_mean = l->mpe_mean = l->maxpe_mean = l->termination_rate = kNaN;
      return;
    }
    double r = 0, len = 0, mpe = 0, maxpe = 0, term = 0;
    for (const auto& e : ep_window) {
      r += e.ep_return;
      len += static_cast<double>(e.length);
      mpe += e.mpe;
      maxpe += e.maxpe;
      term += e.cause == "time_limit" ? 0.0 : 1.0;
    }
    const double n = static_cast<double>(ep_window.size());
    l->ep_rew_mean = r / n;
    l->ep_len_mean = len / n;
    const bool has_path = cfg.run.task == "flight";  // Pendulum has no path error
    l->mpe_mean = has_path ? mpe / n : kNaN;
    l->maxpe_mean = has_path ? maxpe / n : kNaN;
    l->termination_rate = term / n;
  }

  std::string path(const std::string& name) const { return opts.run_dir + "/" + name; }

  // Opens the run directory on the first iteration: fresh (config + CSV header) or resumed
  // (CSV cut back to the checkpoint's iteration so rows never repeat).
  void open_files() {
    if (files_open || opts.run_dir.empty()) return;
    files_open = true;
    make_dirs(opts.run_dir);
    const std::string csv = path("progress.csv");
    if (!resumed) {
      if (file_exists(path("checkpoint.pt")))
        throw Error("run directory " + opts.run_dir +
                    " already holds a run; continue it with --resume " + opts.run_dir +
                    " or choose another name with --set run.name=NAME");
      write_file_atomic(path("config.yaml"), config::to_yaml(cfg));
      std::string header;
      for (const auto& c : csv_columns()) header += (header.empty() ? "" : ",") + c;
      write_file_atomic(csv, header + "\n");
      return;
    }
    std::string kept;
    std::ifstream in(csv);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first || std::atoll(line.c_str()) <= iteration) kept += line + "\n";
      first = false;
    }
    write_file_atomic(csv, kept);
  }

  void append_csv(const IterationLog& l) {
    if (opts.run_dir.empty()) return;
    std::ofstream out(path("progress.csv"), std::ios::app);
    out << csv_row(l) << "\n";
  }

  void report(const IterationLog& l) {
    const double remaining = static_cast<double>(cfg.ppo.total_timesteps - num_timesteps);
    const double eta = l.fps > 0 ? remaining / l.fps : kNaN;
    char buf[256];
    std::snprintf(
        buf, sizeof buf, "iter %lld  %lld/%lld steps  %.0f steps/s  ETA %s  reward %.3g  MPE %s",
        static_cast<long long>(l.iteration), static_cast<long long>(l.total_timesteps),
        static_cast<long long>(cfg.ppo.total_timesteps), l.fps, hms(eta).c_str(), l.ep_rew_mean,
        std::isnan(l.mpe_mean) || cfg.run.task != "flight" ? "-"
                                                           : (fmt_num(l.mpe_mean) + " m").c_str());
    if (opts.progress_line) {
      std::printf("\r\033[K%s", buf);
      std::fflush(stdout);
    } else if (opts.log_iterations) {
      spdlog::info("{}  kl {:.4f}  clip {:.3f}  ev {:.3f}{}", buf, l.approx_kl, l.clip_fraction,
                   l.explained_variance,
                   std::isnan(l.eval_maxpe_mean) && std::isnan(l.eval_return_mean)
                       ? std::string()
                       : "  eval return " + fmt_num(l.eval_return_mean) + " MaxPE " +
                             fmt_num(l.eval_maxpe_mean));
    }
  }
};

Trainer::Trainer(ExperimentConfig cfg, std::unique_ptr<env::VecEnv> env, TrainerOptions opts)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = std::move(cfg);
  m.opts = std::move(opts);
  configure_threads(m.cfg.run);
  m.env = env ? std::move(env) : make_env(m.cfg);
  if (m.env->num_envs() != m.cfg.ppo.n_envs)
    throw Error("ppo.n_envs = " + std::to_string(m.cfg.ppo.n_envs) + " but the environment has " +
                std::to_string(m.env->num_envs()) + " rows");
  if (m.cfg.ppo.eval_every > 0) m.eval_env = make_eval_env(m.cfg, *m.env);
  const nn::Dims dims{m.env->obs_dim(), m.env->lam_dim(), m.env->act_dim()};
  // Network initialisation draws from torch's global generator, seeded by the run seed.
  torch::manual_seed(static_cast<uint64_t>(m.cfg.run.seed));
  m.model = nn::make_actor_critic(m.cfg.model, dims);
  m.learner = std::make_unique<PpoLearner>(m.model, m.cfg.ppo);
  m.pool = std::make_unique<ThreadPool>(m.cfg.run.threads);
  m.fast.resize(m.pool->size());
  const uint64_t seed = static_cast<uint64_t>(m.cfg.run.seed);
  for (int i = 0; i < m.env->num_envs(); ++i) m.row_rng.emplace_back(seed, kSamplingStream + i);
  m.shuffle_rng = Rng(seed, kShuffleStream);
  m.allocate();
  env::StepOutputs out;
  out.obs = m.obs_at(0);
  out.lam = m.lam_at(0);
  m.env->reset(out);
}

Trainer::~Trainer() = default;

std::unique_ptr<Trainer> Trainer::resume(const std::string& run_dir, TrainerOptions opts,
                                         const std::vector<std::string>& overrides) {
  const std::string ck = run_dir + "/checkpoint.pt";
  if (!file_exists(ck))
    throw CheckpointError("no checkpoint to resume from: " + ck + " does not exist");
  ExperimentConfig cfg = checkpoint_config(ck, overrides);
  opts.run_dir = run_dir;
  auto t = std::make_unique<Trainer>(cfg, nullptr, opts);
  t->load_checkpoint_bytes(read_file(ck), ck);
  return t;
}

bool Trainer::finished() const { return impl_->num_timesteps >= impl_->cfg.ppo.total_timesteps; }

IterationLog Trainer::iterate() {
  Impl& m = *impl_;
  m.open_files();
  IterationLog log;
  // 1. Collect a rollout.
  const auto [t_env, t_inf] = m.collect();
  log.rollout_s = t_env;
  log.inference_s = t_inf + m.evaluate_rollout();
  // 2. GAE on the rollout (float32, SB3's order).
  auto t0 = Clock::now();
  const int64_t S = m.T * m.N;
  compute_gae(m.T, m.N, m.rewards.data_ptr<float>(), m.values.data_ptr<float>(), m.dones.data(),
              m.last_values.data_ptr<float>(), m.cfg.ppo.gamma, m.cfg.ppo.gae_lambda,
              m.advantages.data_ptr<float>(), m.returns.data_ptr<float>());
  RolloutTensors data;
  data.obs = m.obs.narrow(0, 0, m.T).reshape({S, m.od});
  if (m.ld > 0) data.lam = m.lam.narrow(0, 0, m.T).reshape({S, m.ld});
  data.actions = m.actions.reshape({S, m.ad});
  data.old_log_prob = m.log_prob;
  data.old_values = m.values;
  data.advantages = m.advantages;
  data.returns = m.returns;
  log.explained_variance =
      explained_variance(m.values.data_ptr<float>(), m.returns.data_ptr<float>(), S);
  log.gae_s = seconds_since(t0);
  // 3. Update.
  const double progress_remaining =
      1.0 - static_cast<double>(m.num_timesteps) / static_cast<double>(m.cfg.ppo.total_timesteps);
  const UpdateStats u = m.learner->update(
      data, progress_remaining, [&](int64_t n) { return random_permutation(n, m.shuffle_rng); });
  log.update_s = u.seconds;
  // The last observation starts the next rollout.
  m.obs[0].copy_(m.obs[m.T]);
  if (m.ld > 0) m.lam[0].copy_(m.lam[m.T]);
  ++m.iteration;
  // 4. Log.
  log.iteration = m.iteration;
  log.total_timesteps = m.num_timesteps;
  log.time_elapsed = seconds_since(m.t_start);
  log.fps =
      static_cast<double>(m.num_timesteps - m.start_timesteps) / std::max(log.time_elapsed, 1e-9);
  m.fill_episode_stats(&log);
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
  // 5. Evaluate on the fixed set and keep the best model.
  const int ev = m.cfg.ppo.eval_every;
  if (ev > 0 && (m.iteration % ev == 0 || finished()) && m.eval_env) {
    m.evaluate_fixed_set(&log);
    const double score = m.eval_score(log);
    if (std::isnan(m.best_eval) || score > m.best_eval) {
      m.best_eval = score;
      if (!m.opts.run_dir.empty()) nn::save_weights(*m.model, m.path("best.weights"));
    }
  }
  m.append_csv(log);
  // 6. Checkpoint on schedule.
  const int ce = m.cfg.ppo.checkpoint_every;
  if (!m.opts.run_dir.empty() && ce > 0 && m.iteration % ce == 0)
    save_checkpoint(m.path("checkpoint.pt"));
  m.report(log);
  return log;
}

void Trainer::train(int64_t max_iterations, const std::function<bool()>& should_stop) {
  Impl& m = *impl_;
  m.t_start = Clock::now();
  m.start_timesteps = m.num_timesteps;
  spdlog::info(
      "training {} ({}, {} parameters) on {} for {} steps: {} envs x {} steps, batch {}, {} epochs",
      m.cfg.run.name, m.model->architecture(), m.model->parameter_count().real, m.cfg.run.task,
      m.cfg.ppo.total_timesteps, m.N, m.T, m.cfg.ppo.batch_size, m.cfg.ppo.n_epochs);
  int64_t done = 0;
  while (!finished() && (max_iterations < 0 || done < max_iterations) &&
         !(should_stop && should_stop())) {
    iterate();
    ++done;
  }
  if (m.opts.progress_line) std::printf("\n");
  if (m.opts.run_dir.empty()) return;
  m.open_files();
  save_checkpoint(m.path("checkpoint.pt"));
  nn::save_weights(*m.model, m.path("policy.weights"));
  spdlog::info("run directory {}: checkpoint.pt, policy.weights{}", m.opts.run_dir,
               file_exists(m.path("best.weights")) ? ", best.weights" : "");
}

std::string Trainer::checkpoint_bytes() const {
  const Impl& m = *impl_;
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kCheckpointFormat)));
  ar.write("config", c10::IValue(config::to_yaml(m.cfg)));
  const std::vector<char> w = nn::serialize_weights(*m.model);
  ar.write("weights", bytes_tensor(std::string(w.begin(), w.end())));
  ar.write("optimizer", bytes_tensor(m.learner->save_optimizer()));
  ar.write("env_state", bytes_tensor(m.env->save_state()));
  // Every random stream: action noise per row, minibatch shuffling, torch's global generator.
  auto rr = torch::empty({m.N, 4}, torch::kInt64);
  for (int64_t i = 0; i < m.N; ++i)
    std::memcpy(rr.data_ptr<int64_t>() + 4 * i, m.row_rng[i].state(), 4 * sizeof(uint64_t));
  ar.write("row_rng", rr);
  auto sr = torch::empty({4}, torch::kInt64);
  std::memcpy(sr.data_ptr<int64_t>(), m.shuffle_rng.state(), 4 * sizeof(uint64_t));
  ar.write("shuffle_rng", sr);
  ar.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  auto counters = torch::tensor({m.num_timesteps, m.iteration, m.episodes, m.learner->n_updates()},
                                torch::kInt64);
  ar.write("counters", counters);
  ar.write("best_eval", torch::tensor({m.best_eval}, torch::kFloat64));
  // The next rollout's first observation, and the episode-statistics window.
  ar.write("obs0", m.obs[0].clone());
  if (m.ld > 0) ar.write("lam0", m.lam[0].clone());
  auto win = torch::zeros({static_cast<int64_t>(m.ep_window.size()), 8}, torch::kFloat64);
  int64_t j = 0;
  for (const auto& e : m.ep_window) {
    double* p = win.data_ptr<double>() + 8 * j++;
    p[0] = static_cast<double>(e.row);
    p[1] = static_cast<double>(e.index);
    p[2] = e.ep_return;
    p[3] = static_cast<double>(e.length);
    p[4] = e.mpe;
    p[5] = e.maxpe;
    p[6] = e.cause == "time_limit" ? 0.0 : 1.0;
    p[7] = e.lam_bar;
  }
  ar.write("episode_window", win);
  std::ostringstream os;
  ar.save_to(os);
  return os.str();
}

void Trainer::load_checkpoint_bytes(const std::string& bytes, const std::string& what) {
  Impl& m = *impl_;
  try {
    torch::serialize::InputArchive ar;
    open_checkpoint(ar, bytes, what);
    // A fresh tensor per key: InputArchive::read into a defined tensor would set_() it in place.
    const auto get = [&](const char* key) {
      torch::Tensor x;
      ar.read(key, x);
      return x;
    };
    torch::Tensor t = get("weights");
    const std::string w = tensor_bytes(t);
    nn::deserialize_weights(*m.model, std::vector<char>(w.begin(), w.end()), what);
    t = get("optimizer");
    m.learner->load_optimizer(tensor_bytes(t));
    t = get("env_state");
    m.env->load_state(tensor_bytes(t));
    t = get("row_rng");
    if (t.dim() != 2 || t.size(0) != m.N || t.size(1) != 4)
      throw CheckpointError(what + ": holds " + std::to_string(t.size(0)) +
                            " sampling streams, this run has " + std::to_string(m.N) + " envs");
    for (int64_t i = 0; i < m.N; ++i)
      m.row_rng[i].set_state(reinterpret_cast<const uint64_t*>(t.data_ptr<int64_t>() + 4 * i));
    t = get("shuffle_rng");
    m.shuffle_rng.set_state(reinterpret_cast<const uint64_t*>(t.data_ptr<int64_t>()));
    t = get("torch_rng");
    at::Generator gen = at::detail::getDefaultCPUGenerator();  // a handle sharing the global state
    gen.set_state(t);
    t = get("counters");
    const int64_t* c = t.data_ptr<int64_t>();
    m.num_timesteps = c[0];
    m.iteration = c[1];
    m.episodes = c[2];
    m.learner->set_n_updates(c[3]);
    t = get("best_eval");
    m.best_eval = t.data_ptr<double>()[0];
    t = get("obs0");
    if (t.sizes() != m.obs[0].sizes())
      throw CheckpointError(what + ": observation buffer shape does not match this run");
    m.obs[0].copy_(t);
    if (m.ld > 0) {
      t = get("lam0");
      m.lam[0].copy_(t);
    }
    t = get("episode_window");
    m.ep_window.clear();
    for (int64_t j = 0; j < t.size(0); ++j) {
      const double* p = t.data_ptr<double>() + 8 * j;
      env::EpisodeInfo e;
      e.row = static_cast<int64_t>(p[0]);
      e.index = static_cast<int64_t>(p[1]);
      e.ep_return = p[2];
      e.length = static_cast<int64_t>(p[3]);
      e.mpe = p[4];
      e.maxpe = p[5];
      e.cause = p[6] != 0.0 ? "terminated" : "time_limit";
      e.lam_bar = p[7];
      m.ep_window.push_back(e);
    }
  } catch (const c10::Error& e) {
    throw CheckpointError(what + ": unreadable or incomplete checkpoint (" +
                          e.what_without_backtrace() + ")");
  }
  m.resumed = true;
}

void Trainer::save_checkpoint(const std::string& path) const {
  write_file_atomic(path, checkpoint_bytes());
}

std::shared_ptr<nn::ActorCriticImpl> Trainer::model() const { return impl_->model; }
const ExperimentConfig& Trainer::config() const { return impl_->cfg; }
int64_t Trainer::num_timesteps() const { return impl_->num_timesteps; }
int64_t Trainer::iteration() const { return impl_->iteration; }
const std::string& Trainer::run_dir() const { return impl_->opts.run_dir; }

}  // namespace hyperrl::rl
