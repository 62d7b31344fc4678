// eval protocols: identical episode sets across policies and runs; the worst-case trace.
#include "hyperrl/eval/protocol.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "hyperrl/config/config.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/tasks/experiment.h"

using namespace hyperrl;

namespace {
// Constant small action: a policy that flies differently from trim.
class ConstantPolicy final : public eval::Policy {
 public:
  void act(const float*, const float*, int n, float* a) override {
    for (int i = 0; i < n * 4; ++i) a[i] = (i % 4 == 1) ? 0.05f : 0.0f;
  }
};
env::EnvConfig short_config() {
  env::EnvConfig c;
  c.aircraft = std::string(HYPERRL_SOURCE_DIR) + "/configs/aircraft/cz150_surrogate.yaml";
  c.episode_s = 4.0;  // 100 steps: enough for a flutter onset in the first 70 %
  return c;
}
}  // namespace

TEST_CASE("eval: every policy flies the identical episode set, every run", "[eval]") {
  const env::EnvConfig cfg = short_config();
  for (env::Protocol proto : {env::Protocol::kStatic, env::Protocol::kFlutter}) {
    eval::ProtocolOptions o;
    o.episodes = cfg.eval_set(proto, 12);
    o.rows = 5;  // several episodes per row
    o.threads = 2;
    auto trim = eval::trim_policy();
    ConstantPolicy other;
    other.set_label("const");
    const auto a = eval::run_protocol(*trim, cfg, o);
    const auto b = eval::run_protocol(other, cfg, o);
    o.rows = 12;
    o.threads = 1;
    const auto c = eval::run_protocol(*trim, cfg, o);
    REQUIRE(a.size() == 12);
    REQUIRE(b.size() == 12);
    REQUIRE(c.size() == 12);
    bool some_differ = false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].index == static_cast<int64_t>(i));
      CHECK(a[i].actuator == b[i].actuator);
      CHECK(a[i].lam_bar == b[i].lam_bar);
      // the same policy on another batch layout and thread count: bit-identical metrics
      CHECK(a[i].mpe == c[i].mpe);
      CHECK(a[i].maxpe == c[i].maxpe);
      some_differ |= a[i].mpe != b[i].mpe;
    }
    CHECK(some_differ);  // the two policies really flew differently
  }
}

TEST_CASE("eval: the worst-case trace is the episode with the largest MaxPE", "[eval]") {
  const env::EnvConfig cfg = short_config();
  eval::ProtocolOptions o;
  o.episodes = cfg.eval_set(env::Protocol::kStatic, 8);
  auto trim = eval::trim_policy();
  const auto recs = eval::run_protocol(*trim, cfg, o);
  const int64_t w = eval::worst_case(recs, "trim", "static");
  REQUIRE(w >= 0);
  for (const auto& r : recs) CHECK(r.maxpe <= recs[static_cast<std::size_t>(w)].maxpe);
  const std::string path =
      (std::filesystem::temp_directory_path() / "hyperrl_worst_trace.csv").string();
  const int64_t steps = eval::write_trace(
      *trim, cfg, o.episodes.single(recs[static_cast<std::size_t>(w)].index), path);
  CHECK(steps > 0);
  // The trace's largest path error is the record's MaxPE (same episode, same stream).
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> cols;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  const auto col = std::find(cols.begin(), cols.end(), "path_error") - cols.begin();
  REQUIRE(col < static_cast<long>(cols.size()));
  double trace_max = 0;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ls(line);
    std::string f;
    for (long i = 0; i <= col; ++i) std::getline(ls, f, ',');
    trace_max = std::max(trace_max, std::stod(f));
  }
  CHECK(trace_max == Approx(recs[static_cast<std::size_t>(w)].maxpe).epsilon(1e-6));
  std::filesystem::remove(path);
}

namespace {
// The first observation and λ of every episode of a set: two episodes share them only by accident.
std::set<std::vector<float>> fingerprints(const env::EnvConfig& cfg, const env::EpisodeSet& set) {
  env::FlightEnvOptions o;
  o.num_envs = static_cast<int>(set.count);
  o.threads = 2;
  o.episodes = set;
  env::FlightVecEnv venv(cfg, o);
  const std::size_t n = static_cast<std::size_t>(set.count);
  std::vector<float> obs(n * env::kObsDim), lam(n * env::kLamDim);
  env::StepOutputs out;
  out.obs = obs.data();
  out.lam = lam.data();
  venv.reset(out);
  std::set<std::vector<float>> fp;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<float> r(obs.begin() + i * env::kObsDim, obs.begin() + (i + 1) * env::kObsDim);
    r.insert(r.end(), lam.begin() + i * env::kLamDim, lam.begin() + (i + 1) * env::kLamDim);
    fp.insert(std::move(r));
  }
  return fp;
}
}  // namespace

TEST_CASE("eval: the validation set shares no episode with any reported set", "[eval]") {
  // Every shipped experiment: the config itself refuses eval.seed == env.eval_seed ...
  for (const auto& f :
       std::filesystem::directory_iterator(std::string(HYPERRL_SOURCE_DIR) + "/experiments")) {
    const auto cfg = config::load_file<tasks::ExperimentConfig>(f.path().string());
    CHECK(cfg.eval.validation_set().seed != cfg.env.eval_set(env::Protocol::kStatic, 1).seed);
  }
  CHECK_THROWS_AS(
      config::load<tasks::ExperimentConfig>(config::Document::parse("eval:\n  seed: 20240601\n")),
      config::ConfigError);
  // ... and the defaults' validation episodes are none of the 1000 episodes of each reported set.
  tasks::ExperimentConfig cfg;
  cfg.env.aircraft = std::string(HYPERRL_SOURCE_DIR) + "/configs/aircraft/cz150_surrogate.yaml";
  cfg.env.mode = "eval";
  const auto val = fingerprints(cfg.env, cfg.eval.validation_set());
  REQUIRE(val.size() == static_cast<std::size_t>(cfg.eval.episodes));
  for (env::Protocol p :
       {env::Protocol::kStatic, env::Protocol::kFlutter, env::Protocol::kNominal}) {
    const auto rep = fingerprints(cfg.env, cfg.env.eval_set(p, 1000));
    CHECK(rep.size() == 1000);
    int shared = 0;
    for (const auto& v : val) shared += static_cast<int>(rep.count(v));
    CHECK(shared == 0);
  }
}

namespace {
// a = W λ: its Jacobian ∂a/∂λ is W everywhere; it also records the largest |λ| it was shown.
class LinearLambdaPolicy final : public eval::Policy {
 public:
  float W[4][6];
  float max_abs_lam = 0.0f;
  LinearLambdaPolicy() {
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 6; ++j) W[i][j] = 0.01f * static_cast<float>((i + 1) * (j - 2));
  }
  void act(const float*, const float* lam, int n, float* a) override {
    for (int r = 0; r < n; ++r)
      for (int i = 0; i < 4; ++i) {
        float s = 0.0f;
        for (int j = 0; j < 6; ++j) {
          s += W[i][j] * lam[r * 6 + j];
          max_abs_lam = std::max(max_abs_lam, std::fabs(lam[r * 6 + j]));
        }
        a[r * 4 + i] = s;
      }
  }
};
// The first n episodes of a protocol's set, flown at once on one thread.
eval::ProtocolOptions first_episodes(const env::EnvConfig& cfg, env::Protocol p, int n) {
  eval::ProtocolOptions o;
  o.episodes = cfg.eval_set(p, n);
  o.rows = n;
  o.threads = 1;
  return o;
}
}  // namespace

TEST_CASE("eval: a policy shown the nominal λ sees zeros while the failure acts", "[eval]") {
  const env::EnvConfig cfg = short_config();
  const eval::ProtocolOptions o = first_episodes(cfg, env::Protocol::kStatic, 8);
  LinearLambdaPolicy seen;
  const auto with_lam = eval::run_protocol(seen, cfg, o);
  CHECK(seen.max_abs_lam > 0.1f);  // static failures show a non-zero λ

  auto inner = std::make_unique<LinearLambdaPolicy>();
  LinearLambdaPolicy* raw = inner.get();
  inner->set_label("lin");
  auto blind = eval::with_nominal_lambda(std::move(inner));
  CHECK(blind->label() == "lin");
  const auto without = eval::run_protocol(*blind, cfg, o);
  CHECK(raw->max_abs_lam == 0.0f);
  // the same failures were applied (the same episodes), flown differently
  bool differ = false;
  for (std::size_t i = 0; i < with_lam.size(); ++i) {
    CHECK(with_lam[i].actuator == without[i].actuator);
    CHECK(with_lam[i].lam_bar == without[i].lam_bar);
    differ |= with_lam[i].maxpe != without[i].maxpe;
  }
  CHECK(differ);
  // and the trim policy, which ignores λ, flies identically either way
  auto trim_blind = eval::with_nominal_lambda(eval::trim_policy());
  auto trim = eval::trim_policy();
  const auto t1 = eval::run_protocol(*trim, cfg, o), t0 = eval::run_protocol(*trim_blind, cfg, o);
  for (std::size_t i = 0; i < t1.size(); ++i) CHECK(t1[i].maxpe == t0[i].maxpe);
}

TEST_CASE("eval: the λ sensitivity of a linear policy is its matrix", "[eval]") {
  const env::EnvConfig cfg = short_config();
  const eval::ProtocolOptions o = first_episodes(cfg, env::Protocol::kFlutter, 4);
  LinearLambdaPolicy lin;
  eval::LambdaSensitivity probe(lin);
  const auto recs = eval::run_protocol(probe, cfg, o);
  CHECK(recs.size() == 4);
  CHECK(probe.states() >= 4 * 100);
  double fro = 0.0;
  for (auto& row : lin.W)
    for (float w : row) fro += static_cast<double>(w) * w;
  CHECK(probe.mean_norm() == Approx(std::sqrt(fro)).epsilon(1e-3));
  const auto comp = probe.mean_component();
  for (int j = 0; j < 6; ++j) {
    double s = 0.0;
    for (int i = 0; i < 4; ++i) s += std::fabs(lin.W[i][j]);
    CHECK(comp[static_cast<std::size_t>(j)] == Approx(s).epsilon(1e-3).margin(1e-6));
  }
  // the trim policy does not use λ at all
  auto trim = eval::trim_policy();
  eval::LambdaSensitivity zero(*trim);
  eval::run_protocol(zero, cfg, o);
  CHECK(zero.mean_norm() == 0.0);
  CHECK_THROWS(eval::LambdaSensitivity(lin, 0.0f));
}

TEST_CASE(
    "eval: an exported .pt flies the hand-written forward of its weights as its weights file does",
    "[eval]") {
  const std::string models = std::string(HYPERRL_SOURCE_DIR) + "/models/";
  for (const std::string v : {"film_hc", "lora64", "mlp"}) {
    INFO(v);
    const auto pt = eval::load_policy(models + v + ".pt");
    const auto weights = eval::load_policy(models + v + ".weights");
    const auto module = eval::load_policy(models + v + ".pt", true);  // the TorchScript forward
    constexpr int n = 50;
    std::vector<float> obs(n * env::kObsDim), lam(n * env::kLamDim);
    for (int i = 0; i < n * env::kObsDim; ++i) obs[i] = std::sin(0.37f * i);
    for (int i = 0; i < n * env::kLamDim; ++i) lam[i] = std::cos(0.91f * i);
    std::vector<float> a(n * env::kActDim), b(a.size()), c(a.size());
    pt->act(obs.data(), lam.data(), n, a.data());
    weights->act(obs.data(), lam.data(), n, b.data());
    module->act(obs.data(), lam.data(), n, c.data());
    CHECK(a == b);  // bit for bit: the same forward of the same weights
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double(a[i]) - c[i]));
    CHECK(worst <= 1e-5);  // and the module's own forward agrees with it to float rounding
  }
}
