// Evaluation protocols: fixed episode sets flown by a deterministic policy, batched across rows.
#include "hyperrl/eval/protocol.h"

#include <torch/script.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/label.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/env/autopilot.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/trace.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fast_actor.h"
#include "hyperrl/nn/torchscript_file.h"

namespace hyperrl::eval {

namespace fs = std::filesystem;

namespace {

// A trained actor evaluated with the hand-written forward of its weights.
class SnapshotPolicy final : public Policy {
 public:
  explicit SnapshotPolicy(const nn::ActorSnapshot& s) : actor_(s), squash_(s.squash) {
    // multiply-adds per row of the main network (the hypernetwork runs per distinct λ)
    cost_ = 0.0;
    for (const nn::Dense& d : s.main) cost_ += static_cast<double>(d.w.rows) * d.w.cols;
    for (const auto* m : {&s.lora_u, &s.lora_v})
      for (const nn::Matrix& x : *m) cost_ += static_cast<double>(x.rows) * x.cols;
  }
  void act(const float* obs, const float* lam, int n, float* actions) override {
    actor_.forward(obs, lam, n, actions);
    nn::squash_actions(squash_, actions, static_cast<int64_t>(n) * env::kActDim);
  }
  double cost() const override { return cost_; }

 private:
  nn::FastActor actor_;
  std::string squash_;
  double cost_ = 1.0;
};

// An exported TorchScript actor: forward(obs, lam) -> mean.
class TorchScriptPolicy final : public Policy {
 public:
  explicit TorchScriptPolicy(torch::jit::Module m) : module_(std::move(m)) { module_.eval(); }
  void act(const float* obs, const float* lam, int n, float* actions) override {
    c10::InferenceMode guard;
    auto o = torch::from_blob(const_cast<float*>(obs), {n, env::kObsDim}, torch::kFloat32);
    auto l = torch::from_blob(const_cast<float*>(lam), {n, env::kLamDim}, torch::kFloat32);
    const c10::IValue r = module_.forward({o, l});
    if (!r.isTensor())
      throw Error("TorchScript policy: forward(obs, lam) must return a tensor, got " + r.tagKind());
    const torch::Tensor t = r.toTensor();
    // checked before any copy: a [B, 1] or float64 output would be read past its end or misread
    if (t.dim() != 2 || t.size(0) != n || t.size(1) != env::kActDim)
      throw Error("TorchScript policy: forward(obs, lam) must return [" + std::to_string(n) + ", " +
                  std::to_string(env::kActDim) + "] actions, got " + c10::str(t.sizes()));
    if (t.scalar_type() != torch::kFloat32)
      throw Error("TorchScript policy: forward(obs, lam) must return float32 actions, got " +
                  std::string(c10::toString(t.scalar_type())));
    const torch::Tensor out = t.contiguous();
    std::memcpy(actions, out.data_ptr<float>(),
                sizeof(float) * static_cast<std::size_t>(n) * env::kActDim);
  }
  bool calls_blas() const override { return true; }

 private:
  torch::jit::Module module_;
};

// Whether the snapshot's fast forward gives `policy`'s actions (within 1e-5) on a fixed batch of
// observations in [-1, 1] and failure vectors of every sign, one row of λ = 0.
bool same_actions(Policy& policy, const nn::ActorSnapshot& snap) {
  constexpr int kRows = 32;
  std::vector<float> obs(kRows * env::kObsDim), lam(kRows * env::kLamDim);
  Rng rng(12345, 0);
  for (float& v : obs) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  for (int i = env::kLamDim; i < kRows * env::kLamDim; ++i)
    lam[i] = static_cast<float>(rng.uniform(-1.0, 1.0));
  std::vector<float> a(kRows * env::kActDim), b(kRows * env::kActDim);
  try {
    policy.act(obs.data(), lam.data(), kRows, a.data());
  } catch (const std::exception&) {
    return false;
  }
  nn::FastActor fast(snap);
  fast.forward(obs.data(), lam.data(), kRows, b.data());
  nn::squash_actions(snap.squash, b.data(), static_cast<int64_t>(b.size()));
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(std::abs(a[i] - b[i]) <= 1e-5f)) return false;
  return true;
}

class TrimPolicy final : public Policy {
 public:
  void act(const float*, const float*, int n, float* actions) override {
    std::fill(actions, actions + static_cast<std::ptrdiff_t>(n) * env::kActDim, 0.0f);
  }
};

bool is_torchscript(const std::string& path) {
  // TorchScript archives are zip files whose first entry is <name>/data.pkl or similar.
  std::ifstream in(path, std::ios::binary);
  char magic[2] = {0, 0};
  in.read(magic, 2);
  return in && magic[0] == 'P' && magic[1] == 'K' && fs::path(path).extension() == ".pt";
}

}  // namespace

std::string policy_label(const std::string& path) {
  fs::path p(path);
  if (p.filename().empty()) p = p.parent_path();  // trailing slash
  std::string stem = fs::is_directory(p) ? p.filename().string() : p.stem().string();
  if (stem.size() > 8 && stem.substr(stem.size() - 8) == ".weights") stem.resize(stem.size() - 8);
  if (const std::string why = label_problem(stem); !why.empty())
    throw Error("policy '" + path + "': its label '" + stem + "' (the file or folder name) " + why +
                "; labels go into CSV and Markdown tables unquoted, so rename it without a "
                "comma, a double quote, '|' or a control character");
  return stem;
}

std::unique_ptr<Policy> load_policy(const std::string& path, bool module_forward) {
  if (!fs::exists(path)) throw CheckpointError("policy '" + path + "' does not exist");
  std::unique_ptr<Policy> policy;
  if (!fs::is_directory(path) && is_torchscript(path)) {
    torch::jit::Module m = nn::load_torchscript(path);
    if (!m.find_method("forward"))
      throw CheckpointError("'" + path +
                            "' is a torch archive without forward(obs, lam), not an exported "
                            "policy (a checkpoint? give its run directory or policy.pt)");
    const torch::jit::Module m_probe = m;  // shares the module's weights
    policy = std::make_unique<TorchScriptPolicy>(std::move(m));
    // one probe row: a policy of another task fails here with a clear message, not mid-episode
    std::vector<float> obs(env::kObsDim, 0.0f), lam(env::kLamDim, 0.0f), act(env::kActDim);
    try {
      policy->act(obs.data(), lam.data(), 1, act.data());
    } catch (const Error& e) {
      throw CheckpointError("'" + path + "' is not a CZ-150 path-following policy: " + e.what());
    } catch (const c10::Error& e) {
      throw CheckpointError("'" + path + "' is not a CZ-150 path-following policy: forward(obs[1," +
                            std::to_string(env::kObsDim) + "], lam[1," +
                            std::to_string(env::kLamDim) +
                            "]) fails: " + e.what_without_backtrace());
    } catch (const std::exception& e) {  // the TorchScript interpreter's own exceptions
      std::string why = e.what();
      if (const auto nl = why.rfind("RuntimeError: "); nl != std::string::npos)
        why = why.substr(nl);
      throw CheckpointError("'" + path + "' is not a CZ-150 path-following policy: forward(obs[1," +
                            std::to_string(env::kObsDim) + "], lam[1," +
                            std::to_string(env::kLamDim) + "]) fails: " + why);
    }
    // A module hyperrl exported flies through the hand-written forward of its own weights (the
    // evaluation then equals the run's, and is faster), once it gives the module's actions on a
    // probe batch; any other module keeps its TorchScript forward.
    nn::ActorSnapshot snap;
    if (!module_forward && exporter::snapshot_of_torchscript(m_probe, &snap) &&
        snap.dims.obs == env::kObsDim && snap.dims.lam == env::kLamDim &&
        snap.dims.act == env::kActDim && same_actions(*policy, snap))
      policy = std::make_unique<SnapshotPolicy>(snap);
  } else {
    const std::string weights = nn::find_policy_weights(path);
    nn::LoadedPolicy lp = nn::load_policy(weights);
    if (lp.dims.obs != env::kObsDim || lp.dims.lam != env::kLamDim || lp.dims.act != env::kActDim)
      throw CheckpointError("policy '" + path + "' is not a CZ-150 path-following policy (dims " +
                            std::to_string(lp.dims.obs) + "/" + std::to_string(lp.dims.lam) + "/" +
                            std::to_string(lp.dims.act) + ")");
    policy = std::make_unique<SnapshotPolicy>(lp.model->actor_snapshot());
  }
  policy->set_label(policy_label(path));
  return policy;
}

std::unique_ptr<Policy> trim_policy() {
  auto p = std::make_unique<TrimPolicy>();
  p->set_label("trim");
  return p;
}

namespace {
class AutopilotPolicy final : public Policy {
 public:
  AutopilotPolicy(const env::EnvConfig& cfg, bool aware)
      : ap_(cfg, env::load_aircraft(cfg), aware) {}
  void act(const float* obs, const float* lam, int n, float* actions) override {
    ap_.act(obs, lam, n, actions);
  }
  void start(const uint8_t* first, int n) override { ap_.start(first, n); }

 private:
  env::Autopilot ap_;
};
}  // namespace

bool is_builtin_controller(const std::string& name) {
  return name == "autopilot" || name == "autopilot_lambda";
}

std::unique_ptr<Policy> builtin_controller(const std::string& name, const env::EnvConfig& cfg) {
  if (!is_builtin_controller(name))
    throw Error("unknown built-in controller '" + name + "' (autopilot, autopilot_lambda)");
  auto p = std::make_unique<AutopilotPolicy>(cfg, name == "autopilot_lambda");
  p->set_label(name);
  return p;
}

std::unique_ptr<Policy> load_policy_or_controller(const std::string& path,
                                                  const env::EnvConfig& cfg, bool module_forward) {
  return is_builtin_controller(path) ? builtin_controller(path, cfg)
                                     : load_policy(path, module_forward);
}

namespace {
class NominalLambdaPolicy final : public Policy {
 public:
  explicit NominalLambdaPolicy(std::unique_ptr<Policy> inner) : inner_(std::move(inner)) {
    set_label(inner_->label());
  }
  void act(const float* obs, const float*, int n, float* actions) override {
    zeros_.assign(static_cast<std::size_t>(n) * env::kLamDim, 0.0f);
    inner_->act(obs, zeros_.data(), n, actions);
  }
  void start(const uint8_t* first, int n) override { inner_->start(first, n); }
  bool calls_blas() const override { return inner_->calls_blas(); }
  double cost() const override { return inner_->cost(); }

 private:
  std::unique_ptr<Policy> inner_;
  std::vector<float> zeros_;
};
}  // namespace

std::unique_ptr<Policy> with_nominal_lambda(std::unique_ptr<Policy> inner) {
  return std::make_unique<NominalLambdaPolicy>(std::move(inner));
}

LambdaSensitivity::LambdaSensitivity(Policy& inner, float h)
    : inner_(inner), h_(h), comp_sum_(env::kLamDim, 0.0) {
  if (!(h > 0.0f)) throw Error("LambdaSensitivity: the difference step must be > 0");
  set_label(inner.label());
}

void LambdaSensitivity::act(const float* obs, const float* lam, int n, float* actions) {
  inner_.act(obs, lam, n, actions);
  const std::size_t nl = static_cast<std::size_t>(n) * env::kLamDim;
  const std::size_t na = static_cast<std::size_t>(n) * env::kActDim;
  lam_.assign(lam, lam + nl);
  plus_.resize(na);
  minus_.resize(na);
  std::vector<double> norm2(static_cast<std::size_t>(n), 0.0);
  const auto row_lam = [](auto* base, int i) {
    return base + static_cast<std::size_t>(i) * env::kLamDim;
  };
  for (int j = 0; j < env::kLamDim; ++j) {
    for (int i = 0; i < n; ++i) row_lam(lam_.data(), i)[j] = row_lam(lam, i)[j] + h_;
    inner_.act(obs, lam_.data(), n, plus_.data());
    for (int i = 0; i < n; ++i) row_lam(lam_.data(), i)[j] = row_lam(lam, i)[j] - h_;
    inner_.act(obs, lam_.data(), n, minus_.data());
    for (int i = 0; i < n; ++i) row_lam(lam_.data(), i)[j] = row_lam(lam, i)[j];
    for (std::size_t k = 0; k < na; ++k) {
      const double d = (static_cast<double>(plus_[k]) - minus_[k]) / (2.0 * h_);
      norm2[k / env::kActDim] += d * d;
      comp_sum_[static_cast<std::size_t>(j)] += std::fabs(d);
    }
  }
  for (double x : norm2) norm_sum_ += std::sqrt(x);
  states_ += n;
}

double LambdaSensitivity::mean_norm() const {
  return states_ ? norm_sum_ / static_cast<double>(states_)
                 : std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> LambdaSensitivity::mean_component() const {
  std::vector<double> out(comp_sum_.size(), std::numeric_limits<double>::quiet_NaN());
  if (states_)
    for (std::size_t j = 0; j < out.size(); ++j)
      out[j] = comp_sum_[j] / static_cast<double>(states_);
  return out;
}

namespace {

env::EnvConfig eval_config(const env::EnvConfig& cfg) {
  env::EnvConfig c = cfg;
  c.mode = "eval";
  return c;
}

env::PolicyFn act_of(Policy& policy) {
  return [&policy](const float* obs, const float* lam, int n, float* actions) {
    policy.act(obs, lam, n, actions);
  };
}

env::StartFn start_of(Policy& policy) {
  return [&policy](const uint8_t* first, int n) { policy.start(first, n); };
}

}  // namespace

std::vector<EpisodeRecord> run_protocol(Policy& policy, const env::EnvConfig& cfg,
                                        const ProtocolOptions& opt, const Progress& progress) {
  const env::EpisodeSet& set = opt.episodes;
  if (set.protocol == env::Protocol::kTrain)
    throw Error("eval: the training stream is not an evaluation set");
  if (set.count < 1) throw Error("eval: --episodes must be >= 1");
  const int rows = static_cast<int>(std::min<int64_t>(std::max(opt.rows, 1), set.count));
  env::FlightEnvOptions eo;
  eo.num_envs = rows;
  eo.episodes = set;
  eo.threads = opt.threads;
  env::FlightVecEnv venv(eval_config(cfg), eo);
  int64_t done = 0;
  const auto count = [&](int64_t step, const std::vector<env::EpisodeInfo>& ended) {
    done += static_cast<int64_t>(ended.size());
    if (progress && step > 0) progress(done, set.count);
  };
  std::vector<EpisodeRecord> records;
  records.reserve(static_cast<std::size_t>(set.count));
  for (const env::EpisodeInfo& info :
       env::run_episodes(venv, set, act_of(policy), count, start_of(policy))) {
    records.push_back(record_of(info, policy.label(), env::to_string(set.protocol)));
  }
  return records;
}

int64_t write_trace(Policy& policy, const env::EnvConfig& cfg, const env::EpisodeSet& episode,
                    const std::string& path) {
  if (episode.count != 1)
    throw Error("write_trace: expected one episode, got " + episode.describe());
  env::FlightEnvOptions eo;
  eo.num_envs = 1;
  eo.episodes = episode;
  eo.threads = 1;
  env::FlightVecEnv venv(eval_config(cfg), eo);
  std::ostringstream f;
  const int64_t steps =
      env::run_episodes(venv, episode, act_of(policy), env::trace_writer(venv, f), start_of(policy))
          .front()
          .length;
  write_file_atomic(path, f.str());
  return steps;
}

}  // namespace hyperrl::eval
