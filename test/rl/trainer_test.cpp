// The training loop on Pendulum: seeding, exact resume, checkpoint robustness (in-process, and a
// run from the real binary whose resumed child is SIGKILLed mid-write), and the [slow] learning
// regression (return > −250).
#include "hyperrl/rl/trainer.h"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/rollout.h"
#include "hyperrl/rl/train_state.h"
#include "hyperrl/tasks/embedded.h"
#include "hyperrl/tasks/registry.h"

namespace rl = hyperrl::rl;
namespace tasks = hyperrl::tasks;

namespace {

// A tiny Pendulum run: 4 envs × 64 steps, 2 epochs of 4 minibatches.
tasks::ExperimentConfig tiny_pendulum(int64_t seed = 1) {
  tasks::ExperimentConfig c;
  c.run.task = "pendulum";
  c.run.seed = seed;
  c.run.threads = 2;
  c.model.hidden = {16, 16};
  c.ppo.n_envs = 4;
  c.ppo.n_steps = 64;
  c.ppo.batch_size = 64;
  c.ppo.n_epochs = 2;
  c.ppo.lr = 1e-3;
  c.ppo.gamma = 0.9;
  c.ppo.total_timesteps = 100000;
  c.ppo.eval_every = 0;
  c.pendulum.max_steps = 50;  // several truncations per rollout
  return c;
}

// A trainer on the environments the task registry builds for `c`, holding the resolved experiment
// (as tasks::make_trainer builds it for `hyperrl train`).
struct TaskTrainer : rl::Trainer {
  explicit TaskTrainer(const tasks::ExperimentConfig& c, rl::TrainerOptions o = {})
      : rl::Trainer(c, hyperrl::config::to_yaml(c), tasks::make_train_envs(c), std::move(o)) {}
};

std::vector<torch::Tensor> params_of(rl::Trainer& t) {
  std::vector<torch::Tensor> p;
  for (const auto& x : t.model()->parameters()) p.push_back(x.detach().clone());
  return p;
}

bool same(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!torch::equal(a[i], b[i])) return false;
  return true;
}

std::string temp_dir(const std::string& tag) {
  std::string t = "/tmp/hyperrl_rl_test_" + tag + "_" + std::to_string(::getpid());
  std::system(("rm -rf " + t).c_str());
  return t;
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

}  // namespace

TEST_CASE("same seed gives the same parameters after two iterations; another seed does not",
          "[rl]") {
  TaskTrainer a(tiny_pendulum(1)), b(tiny_pendulum(1)), c(tiny_pendulum(2));
  for (int i = 0; i < 2; ++i) {
    a.iterate();
    b.iterate();
    c.iterate();
  }
  CHECK(a.num_timesteps() == 2 * 4 * 64);
  CHECK(same(params_of(a), params_of(b)));
  CHECK_FALSE(same(params_of(a), params_of(c)));
}

TEST_CASE("the worker count does not change the result", "[rl]") {
  auto c1 = tiny_pendulum(3);
  c1.run.threads = 1;
  auto c2 = tiny_pendulum(3);
  c2.run.threads = 2;
  TaskTrainer a(c1), b(c2);
  a.iterate();
  b.iterate();
  CHECK(same(params_of(a), params_of(b)));
}

TEST_CASE("reward_scale reaches the learner's value targets, not the logged returns", "[rl]") {
  // Pendulum's rewards are in [−16.3, 0] and the initial value head outputs ≈ 0, so the first
  // iteration's value loss is ≈ E[return²]: × s² under reward_scale s, while the episodes and
  // their logged returns stay the same (the first rollout is flown by the same initial policy).
  auto c1 = tiny_pendulum(5), c4 = tiny_pendulum(5);
  c4.ppo.reward_scale = 4.0;
  TaskTrainer a(c1), b(c4);
  const rl::IterationLog la = a.iterate(), lb = b.iterate();
  CHECK(la.ep_rew_mean == lb.ep_rew_mean);
  CHECK(la.ep_len_mean == lb.ep_len_mean);
  const double ratio = lb.value_loss / la.value_loss;
  CHECK(ratio > 12.0);
  CHECK(ratio < 17.0);
}

TEST_CASE("torch and fast rollout inference train alike", "[rl]") {
  auto cf = tiny_pendulum(4), ct = tiny_pendulum(4);
  ct.ppo.rollout_inference = "torch";
  TaskTrainer a(cf), b(ct);
  const auto la = a.iterate(), lb = b.iterate();
  // The two forwards differ by float rounding only; one update later the weights are still close.
  const auto pa = params_of(a), pb = params_of(b);
  for (size_t i = 0; i < pa.size(); ++i) CHECK((pa[i] - pb[i]).abs().max().item<float>() < 1e-3f);
  CHECK(la.value_loss == Approx(lb.value_loss).epsilon(1e-3));
}

TEST_CASE("resume from a checkpoint equals the uninterrupted run bit for bit", "[rl]") {
  TaskTrainer full(tiny_pendulum(5));
  rl::IterationLog full_last;
  for (int i = 0; i < 4; ++i) full_last = full.iterate();

  std::string bytes;
  {
    TaskTrainer first(tiny_pendulum(5));
    first.iterate();
    first.iterate();
    bytes = first.checkpoint_bytes();
  }
  TaskTrainer second(tiny_pendulum(5));
  second.load_checkpoint_bytes(bytes);
  CHECK(second.iteration() == 2);
  rl::IterationLog last;
  second.iterate();
  last = second.iterate();
  CHECK(second.num_timesteps() == full.num_timesteps());
  CHECK(same(params_of(full), params_of(second)));
  // A resumed run also continues with the same optimiser state and logs the same statistics.
  TaskTrainer again(tiny_pendulum(5));
  again.load_checkpoint_bytes(full.checkpoint_bytes());
  CHECK(same(params_of(again), params_of(full)));
  CHECK(std::isfinite(last.ep_rew_mean));
  // The episode window came back whole: the rollout statistics match the uninterrupted run's.
  CHECK(last.ep_rew_mean == full_last.ep_rew_mean);
  CHECK(last.ep_len_mean == full_last.ep_len_mean);
  CHECK(last.termination_rate == full_last.termination_rate);
}

TEST_CASE("the checkpoint keeps every field of the recent episodes", "[rl]") {
  hyperrl::env::EpisodeInfo a, b;
  a.row = 3;
  a.index = 1234567;
  a.ep_return = -12.5;
  a.length = 321;
  a.mpe = 4.25;
  a.maxpe = 19.5;
  a.cause = "path_error";
  a.scenario = "stuck_onset";
  a.actuator = "rudder";
  a.lam_bar = -0.375;
  b.cause = "time_limit";
  b.mpe = b.maxpe = std::nan("");
  const std::string bytes = rl::encode_episodes({a, b});
  const auto back = rl::decode_episodes(bytes, "t");
  REQUIRE(back.size() == 2);
  CHECK(back[0].row == a.row);
  CHECK(back[0].index == a.index);
  CHECK(back[0].ep_return == a.ep_return);
  CHECK(back[0].length == a.length);
  CHECK(back[0].mpe == a.mpe);
  CHECK(back[0].maxpe == a.maxpe);
  CHECK(back[0].cause == "path_error");
  CHECK(back[0].scenario == "stuck_onset");
  CHECK(back[0].actuator == "rudder");
  CHECK(back[0].lam_bar == a.lam_bar);
  CHECK(back[1].cause == "time_limit");
  CHECK(std::isnan(back[1].mpe));
  CHECK(back[1].upset != back[1].upset);  // a diagnostic never set stays NaN through the record
  CHECK_THROWS_AS(rl::decode_episodes(bytes.substr(0, bytes.size() - 3), "t"),
                  hyperrl::CheckpointError);
}

namespace {
template <class T>
void append(std::string& s, const T& v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
void append_str(std::string& s, const std::string& v) {
  append(s, static_cast<uint64_t>(v.size()));
  s += v;
}
}  // namespace

TEST_CASE("episode records of older and newer versions decode by their fields' names", "[rl]") {
  // The record before its header (commit 32ac2e0 and earlier), written out by hand: the count,
  // then per episode row, index, return, length, MPE, MaxPE, cause, scenario, actuator, λ̄,
  // departed (int64) and the 19 diagnostics in their order.
  std::string old;
  append(old, uint64_t{1});
  for (int64_t v : {int64_t{5}, int64_t{77}}) append(old, v);
  append(old, -3.5);
  append(old, int64_t{1500});
  append(old, 1.25);
  append(old, 7.5);
  for (const char* t : {"time_limit", "flutter", "rudder"}) append_str(old, t);
  append(old, 0.25);
  append(old, int64_t{1});
  for (int k = 0; k < 19; ++k) append(old, 100.0 + k);
  const auto back = rl::decode_episodes(old, "old");
  REQUIRE(back.size() == 1);
  CHECK(back[0].row == 5);
  CHECK(back[0].index == 77);
  CHECK(back[0].ep_return == -3.5);
  CHECK(back[0].length == 1500);
  CHECK(back[0].maxpe == 7.5);
  CHECK(back[0].scenario == "flutter");
  CHECK(back[0].actuator == "rudder");
  CHECK(back[0].departed);
  CHECK(back[0].min_airspeed == 100.0);  // the first diagnostic
  CHECK(back[0].recovery_s == 118.0);    // the 19th
  // A newer version's record: a field this one lacks is skipped, one it does not store (here
  // mpe) keeps its default, the others are read by name whatever their order.
  std::string named;
  append(named, uint64_t{0xfffffffffffffffeull});
  append(named, uint64_t{4});
  for (const auto& [name, tag] : std::vector<std::pair<std::string, char>>{
           {"maxpe", 'd'}, {"future_label", 's'}, {"index", 'i'}, {"future_count", 'i'}}) {
    append_str(named, name);
    named += tag;
  }
  append(named, uint64_t{1});
  append(named, 9.75);
  append_str(named, "something new");
  append(named, int64_t{42});
  append(named, int64_t{-1});
  const auto newer = rl::decode_episodes(named, "newer");
  REQUIRE(newer.size() == 1);
  CHECK(newer[0].maxpe == 9.75);
  CHECK(newer[0].index == 42);
  CHECK(newer[0].mpe == hyperrl::env::EpisodeInfo{}.mpe);
  // a field stored with another type is refused, not misread
  std::string wrong = named;
  wrong[wrong.find("index") + 5] = 'd';
  CHECK_THROWS_AS(rl::decode_episodes(wrong, "wrong"), hyperrl::CheckpointError);
}

TEST_CASE("validation flies the fixed set; a task without a path reports NaN path errors", "[rl]") {
  auto c = tiny_pendulum(8);
  c.ppo.eval_every = 1;
  c.eval.episodes = 3;
  TaskTrainer t(c);
  const rl::IterationLog l = t.iterate();
  CHECK(std::isfinite(l.eval_return_mean));
  CHECK(std::isnan(l.eval_mpe_mean));
  CHECK(std::isnan(l.eval_maxpe_mean));
  CHECK(std::isnan(l.mpe_mean));
  CHECK(l.nonfinite_resets == 0);
  // The same weights fly the same set to the same mean return.
  TaskTrainer u(c);
  CHECK(u.iterate().eval_return_mean == l.eval_return_mean);
}

TEST_CASE("a truncated or foreign checkpoint is refused with a clear error", "[rl]") {
  TaskTrainer t(tiny_pendulum(6));
  const std::string bytes = t.checkpoint_bytes();
  CHECK_THROWS_AS(t.load_checkpoint_bytes(bytes.substr(0, bytes.size() / 2), "half.pt"),
                  hyperrl::CheckpointError);
  CHECK_THROWS_AS(t.load_checkpoint_bytes("not a checkpoint", "junk.pt"), hyperrl::CheckpointError);
  auto other = tiny_pendulum(6);
  other.ppo.n_envs = 8;
  other.ppo.batch_size = 64;
  TaskTrainer u(other);
  CHECK_THROWS_AS(u.load_checkpoint_bytes(bytes, "four_envs.pt"), hyperrl::CheckpointError);
}

TEST_CASE("the run directory holds config, progress.csv with SB3 keys, checkpoint and weights",
          "[rl]") {
  const std::string dir = temp_dir("rundir");
  auto c = tiny_pendulum(7);
  c.ppo.total_timesteps = 3 * 4 * 64;
  c.ppo.eval_every = 2;
  c.eval.episodes = 3;
  rl::TrainerOptions o;
  o.run_dir = dir;
  {
    TaskTrainer t(c, o);
    t.train();
  }
  for (const char* f :
       {"config.yaml", "progress.csv", "checkpoint.pt", "policy.weights", "best.weights"})
    CHECK(exists(dir + "/" + f));
  // config.yaml and the checkpoint hold the whole experiment, task sections included, verbatim.
  const std::string yaml = hyperrl::config::to_yaml(c);
  CHECK(yaml.find("pendulum:") != std::string::npos);
  CHECK(hyperrl::read_file(dir + "/config.yaml") == yaml);
  CHECK(rl::checkpoint_config_yaml(dir + "/checkpoint.pt") == yaml);
  CHECK(tasks::run_experiment(dir, {"pendulum.max_steps=60"}).pendulum.max_steps == 60);
  CHECK_THROWS_AS(tasks::run_experiment(dir + "/no_run"), hyperrl::CheckpointError);
  std::ifstream csv(dir + "/progress.csv");
  std::string header, line;
  std::getline(csv, header);
  for (const char* key :
       {"rollout/ep_rew_mean", "rollout/ep_len_mean", "train/policy_gradient_loss",
        "train/value_loss", "train/entropy_loss", "train/approx_kl", "train/clip_fraction",
        "train/explained_variance", "train/std", "time/fps", "time/total_timesteps",
        "rollout/mpe_mean", "rollout/maxpe_mean", "rollout/termination_rate"})
    CHECK(header.find(key) != std::string::npos);
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    // Pendulum has no path: its MPE columns are NaN, written "nan", never an empty cell
    CHECK(line.find(",nan,") != std::string::npos);
    CHECK(line.find(",,") == std::string::npos);
    CHECK(line.back() != ',');
  }
  CHECK(rows == 3);
  // A second fresh run into the same directory is refused (it would overwrite the run).
  CHECK_THROWS_AS(
      [&] {
        TaskTrainer t(c, o);
        t.iterate();
      }(),
      hyperrl::Error);
  // Resuming continues it: the CSV gets the new rows after the old ones.
  {
    auto t = tasks::resume_trainer(dir, tasks::run_experiment(dir, {"ppo.total_timesteps=1280"}));
    CHECK(t->iteration() == 3);
    t->train();
    CHECK(t->iteration() == 5);
  }
  std::ifstream csv2(dir + "/progress.csv");
  rows = -1;
  while (std::getline(csv2, line)) ++rows;
  CHECK(rows == 5);
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("SIGKILL in the middle of a checkpoint write leaves the previous checkpoint loadable",
          "[e2e]") {
  const std::string dir = temp_dir("sigkill");
  const std::string exe = HYPERRL_BINARY;
  // Iteration 1 writes checkpoint.pt normally (through the binary); a forked child resumes the run
  // with a write hook that kills it once half of the next checkpoint.pt.tmp is written.
  const std::string common =
      " --set run.task=pendulum --set ppo.n_envs=4 --set ppo.n_steps=64"
      " --set ppo.batch_size=64 --set ppo.n_epochs=1 --set ppo.checkpoint_every=1"
      " --set ppo.eval_every=0 --set model.kind=mlp --set model.hyper_critic=false"
      " --set model.hidden=[16,16]";
  const std::string first = exe + " train --iterations 1 --set run.out_dir=" + dir +
                            " --set run.name=r" + common + " > " + dir + ".log1 2>&1";
  REQUIRE(std::system(first.c_str()) == 0);
  REQUIRE(exists(dir + "/r/checkpoint.pt"));
  const std::string before = hyperrl::read_file(dir + "/r/checkpoint.pt");

  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    hyperrl::set_write_hook_for_testing([](const std::string& path) {
      const std::string name = "/checkpoint.pt";
      if (path.size() >= name.size() &&
          path.compare(path.size() - name.size(), name.size(), name) == 0)
        ::raise(SIGKILL);
    });
    try {
      auto t = tasks::resume_trainer(dir + "/r", tasks::run_experiment(dir + "/r"));
      t->iterate();
    } catch (...) {
    }
    _exit(0);  // not reached when the hook fires
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGKILL);
  // The half-written temporary file is left behind, as after a real crash.
  std::string tmp;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/r"))
    if (e.path().filename().string().rfind("checkpoint.pt.tmp.", 0) == 0) tmp = e.path().string();
  struct stat st;
  REQUIRE(::stat(tmp.c_str(), &st) == 0);
  CHECK(st.st_size > 0);
  // The old checkpoint is untouched and a run resumes from it.
  CHECK(hyperrl::read_file(dir + "/r/checkpoint.pt") == before);
  auto t = tasks::resume_trainer(dir + "/r", tasks::run_experiment(dir + "/r"));
  CHECK(t->iteration() == 1);
  t->iterate();
  CHECK(t->iteration() == 2);
  std::system(("rm -rf " + dir + " " + dir + ".log1").c_str());
}

TEST_CASE("the embedded experiments are the files in experiments/", "[rl]") {
  for (const std::string name : {"quick", "pendulum"}) {
    const std::string text =
        hyperrl::read_file(std::string(HYPERRL_SOURCE_DIR) + "/experiments/" + name + ".yaml");
    REQUIRE(hyperrl::tasks::embedded_experiment(name) != nullptr);
    CHECK(std::string(hyperrl::tasks::embedded_experiment(name)) == text);
  }
}

TEST_CASE("PPO learns Pendulum-v1: mean return above -250", "[slow]") {
  auto cfg = hyperrl::config::load_file<tasks::ExperimentConfig>(std::string(HYPERRL_SOURCE_DIR) +
                                                                 "/experiments/pendulum.yaml");
  TaskTrainer t(cfg);
  rl::IterationLog log;
  double best = -1e9;
  while (!t.finished()) {
    log = t.iterate();
    if (std::isfinite(log.ep_rew_mean)) best = std::max(best, log.ep_rew_mean);
  }
  WARN("Pendulum: final rollout/ep_rew_mean " << log.ep_rew_mean << " (best " << best << ") after "
                                              << t.num_timesteps() << " steps");
  CHECK(log.ep_rew_mean > -250.0);
}

TEST_CASE("progress.csv rows that do not reach the disk are an error, not a silent gap", "[rl]") {
  const std::string dir = temp_dir("fullprogress");
  rl::RunDir rd(dir + "/r");
  rd.create("run: {}\n");
  rl::IterationLog l;
  l.iteration = 1;
  rd.append_progress(l);  // a writable file takes the row
  CHECK(hyperrl::read_file(rd.file("progress.csv")).find("\n1,") != std::string::npos);
  // /dev/full accepts the open and fails every write with ENOSPC, as a full disk does.
  std::filesystem::remove(rd.file("progress.csv"));
  std::filesystem::create_symlink("/dev/full", rd.file("progress.csv"));
  l.iteration = 2;
  CHECK_THROWS_AS(rd.append_progress(l), hyperrl::Error);
  std::filesystem::remove_all(dir);
}

namespace {
// Records the actions it receives; observations are a fixed pattern, episodes never end.
class RecordingEnv final : public hyperrl::env::VecEnv {
 public:
  int num_envs() const override { return 3; }
  const hyperrl::env::EnvSpec& spec() const override {
    static const hyperrl::env::EnvSpec s = [] {
      hyperrl::env::EnvSpec e;
      e.task = "recording";
      e.obs = {2, "float32", {"o0", "o1"}, {-1, -1}, {1, 1}, {1, 1}};
      e.act = {2, "float32", {"a0", "a1"}, {-1, -1}, {1, 1}, {1, 1}};
      return e;
    }();
    return s;
  }
  void reset(const hyperrl::env::StepOutputs& out) override { fill(out); }
  void step(const float* a, const hyperrl::env::StepOutputs& out) override {
    received.insert(received.end(), a, a + num_envs() * act_dim());
    fill(out);
  }
  std::vector<hyperrl::env::EpisodeInfo> take_finished() override { return {}; }
  void set_episodes(const hyperrl::env::EpisodeSet& s) override { set_ = s; }
  const hyperrl::env::EpisodeSet& episodes() const override { return set_; }
  bool all_done() const override { return false; }
  int64_t nonfinite_resets() const override { return 0; }
  std::string save_state() const override { return {}; }
  void load_state(const std::string&) override {}
  std::vector<float> received;

 private:
  void fill(const hyperrl::env::StepOutputs& out) {
    for (int i = 0; i < num_envs(); ++i) {
      out.obs[2 * i] = 0.5f * static_cast<float>(i) - 0.5f, out.obs[2 * i + 1] = 0.25f;
      out.reward[i] = 0.0f;
      out.terminated[i] = out.truncated[i] = 0;
    }
  }
  hyperrl::env::EpisodeSet set_;
};
}  // namespace

TEST_CASE("A squashed Gaussian stores its sample u and the environment receives tanh(u)", "[rl]") {
  for (const std::string squash : {"none", "tanh"}) {
    INFO(squash);
    torch::manual_seed(3);
    hyperrl::nn::ModelConfig mc;
    mc.hidden = {8};
    mc.log_std_init = 0.5;  // σ ≈ 1.6: many samples beyond ±1
    mc.action_squash = squash;
    auto model = hyperrl::nn::make_actor_critic(mc, {2, 0, 2});
    RecordingEnv env;
    hyperrl::ThreadPool pool(1);
    rl::ActorForward actor(model, pool);
    rl::RolloutBuffer buf(16, env);
    {
      hyperrl::env::StepOutputs out;
      out.obs = buf.obs_at(0);
      std::vector<float> r(3);
      std::vector<uint8_t> t(3), u(3);
      out.reward = r.data(), out.terminated = t.data(), out.truncated = u.data();
      env.reset(out);
    }
    std::vector<hyperrl::Rng> rng;
    for (int i = 0; i < 3; ++i) rng.emplace_back(7, i);
    std::vector<rl::EndedEpisode> ended;
    rl::collect_rollout(env, *model, actor, true, rng, buf, ended);
    const float* u = buf.actions.data_ptr<float>();
    REQUIRE(env.received.size() == static_cast<std::size_t>(buf.actions.numel()));
    int beyond = 0;
    for (std::size_t k = 0; k < env.received.size(); ++k) {
      beyond += std::abs(u[k]) > 1.0f;
      CHECK(env.received[k] == (squash == "tanh" ? std::tanh(u[k]) : u[k]));
    }
    CHECK(beyond > 10);
  }
}
