// Policies: the paper's Table IV parameter counts, FiLM/LoRA identities, gradient flow, λ dedup,
// weight files, the Lipschitz bound (closed form at init, power iteration, empirical ratios) and
// the fast forward against torch. Few test cases: they share one process ([nn] group).
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/analysis.h"
#include "hyperrl/nn/fast_actor.h"
#include "hyperrl/nn/fused.h"
#include "hyperrl/nn/layers.h"

using namespace hyperrl;
using nn::Dims;
using nn::ModelConfig;

namespace {

// The flight task's sizes and Λ_train failure grid (env/task_spec.h, default config).
const Dims kFlight{env::kObsDim, env::kLamDim, env::kActDim};
const std::vector<std::vector<float>>& flight_grid() {
  static const auto grid = env::flight_task_spec("").failure_grid();
  return grid;
}

ModelConfig make_cfg(const std::string& kind, int rank = 16, bool hc = false, bool sn = false) {
  ModelConfig c;
  c.kind = kind;
  c.lora_rank = rank;
  c.hyper_critic = hc;
  c.spectral_norm = sn;
  return c;
}

// Every architecture of the paper, plus spectral norm variants.
std::vector<ModelConfig> all_configs() {
  return {make_cfg("mlp"),
          make_cfg("film"),
          make_cfg("film", 16, true),
          make_cfg("lora", 8),
          make_cfg("lora", 16),
          make_cfg("lora", 16, true),
          make_cfg("lora", 32),
          make_cfg("lora", 48),
          make_cfg("lora", 64),
          make_cfg("mlp", 16, false, true),
          make_cfg("film", 16, true, true),
          make_cfg("lora", 16, true, true)};
}

// Perturbs every parameter so outputs are O(1) and every path matters (init has a 0.01 head, U =
// 0).
void perturb(nn::ActorCriticImpl& m, double scale = 0.3) {
  torch::NoGradGuard g;
  for (auto& p : m.parameters()) p.add_(torch::randn_like(p) * scale);
}

// A batch whose λ rows come from the training grid (few distinct values), obs uniform in [-1, 1].
std::pair<torch::Tensor, torch::Tensor> batch(int64_t b, const Dims& d = kFlight) {
  const auto grid = flight_grid();
  torch::Tensor obs = torch::rand({b, d.obs}) * 2 - 1;
  torch::Tensor lam = torch::zeros({b, d.lam});
  for (int64_t i = 0; i < b; ++i)
    for (int k = 0; k < d.lam; ++k) lam[i][k] = grid[(i * 7) % grid.size()][k];
  return {obs, lam};
}

std::map<std::string, torch::Tensor> params(nn::ActorCriticImpl& m) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : m.named_parameters()) out[p.key()] = p.value();
  return out;
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("hyperrl_nn_test_" + name)).string();
}

}  // namespace

TEST_CASE("parameter counts equal the paper's Table IV; FLOPs", "[nn]") {
  const Dims d = kFlight;
  struct Row {
    ModelConfig cfg;
    int64_t sb3;  // Table IV
    int64_t flops_paper;
  };
  const std::vector<Row> table = {{make_cfg("mlp"), 13897, 14000},
                                  {make_cfg("film"), 23405, 32000},
                                  {make_cfg("film", 16, true), 31510, 32000},
                                  {make_cfg("lora", 16), 19629, 26000},
                                  {make_cfg("lora", 16, true), 23958, 26000},
                                  {make_cfg("lora", 32), 24301, 37000},
                                  {make_cfg("lora", 64), 33645, 57000}};
  for (const auto& row : table) {
    INFO(nn::architecture_name(row.cfg));
    const nn::ParamCount c = nn::count_parameters(row.cfg, d);
    CHECK(c.sb3_equivalent == row.sb3);
    // SB3's unused heads: Linear(40, 4) = 164, and Linear(40, 1) = 41 with +HC.
    CHECK(c.sb3_equivalent - c.real ==
          (row.cfg.kind == "mlp" ? 0 : 164 + (row.cfg.hyper_critic ? 41 : 0)));
    auto model = nn::make_actor_critic(row.cfg, d);
    const nn::ParamCount m = model->parameter_count();
    CHECK(m.real == c.real);
    CHECK(m.sb3_equivalent == c.sb3_equivalent);
    // Table IV rounds FLOPs to 1k; MLP and FiLM match that, LoRA comes out 4-8 % lower (our count
    // charges only matrix products and bias adds; see docs/assumptions.md).
    const double f = static_cast<double>(nn::actor_flops(row.cfg, d));
    if (row.cfg.kind == "lora")
      CHECK(std::abs(f - row.flops_paper) < 0.1 * row.flops_paper);
    else
      CHECK(std::abs(f - row.flops_paper) <= 500);
  }
  // Pendulum dims and spectral norm (buffers are not parameters).
  CHECK(nn::make_actor_critic(make_cfg("mlp"), Dims{3, 0, 1})->parameter_count().real ==
        nn::count_parameters(make_cfg("mlp"), Dims{3, 0, 1}).real);
  CHECK(nn::make_actor_critic(make_cfg("lora", 16, true, true), d)
            ->parameter_count()
            .sb3_equivalent == 23958);
  CHECK_THROWS_AS(nn::make_actor_critic(make_cfg("film"), Dims{3, 0, 1}), Error);
  CHECK(flight_grid().size() == 16);
  // The model: section is validated by the config layer.
  auto read = [](const std::string& yaml) {
    ModelConfig c;
    const config::Document doc = config::Document::parse(yaml, "test.yaml");
    config::read(doc, "model", false, [&](config::Visitor& v) { c.visit(v); });
    return c;
  };
  CHECK(read("model:\n  kind: lora\n  lora_rank: 48\nppo:\n  other: 1\n").lora_rank == 48);
  CHECK_THROWS_AS(read("model:\n  kind: lora\n  lora_rnk: 8\n"), config::ConfigError);
  CHECK_THROWS_AS(read("model:\n  kind: mlp\n  hyper_critic: true\n"), config::ConfigError);
  CHECK_THROWS_AS(read("model:\n  kind: lora\n  lora_rank: 0\n"), config::ConfigError);
}

TEST_CASE("FiLM zero head is the plain net; LoRA is W + U diag(r) V^T; U = 0 is the base layer",
          "[nn]") {
  torch::manual_seed(1);
  torch::NoGradGuard g;
  const auto [obs, lam] = batch(9);

  // Plain forward through the actor's own main layers (read by name).
  auto plain = [&](std::map<std::string, torch::Tensor>& p, const torch::Tensor& x) {
    torch::Tensor h = torch::tanh(torch::linear(x, p["actor.l0.weight"], p["actor.l0.bias"]));
    h = torch::tanh(torch::linear(h, p["actor.l1.weight"], p["actor.l1.bias"]));
    return torch::linear(h, p["actor.out.weight"], p["actor.out.bias"]);
  };

  SECTION("FiLM with a zero head") {
    auto m = nn::make_actor_critic(make_cfg("film", 16, true), kFlight);
    perturb(*m);
    auto p = params(*m);
    CHECK(max_diff(m->action_mean(obs, lam), plain(p, obs)) > 1e-3);  // conditioning matters
    p["actor_head.weight"].zero_();
    p["actor_head.bias"].zero_();
    CHECK(max_diff(m->action_mean(obs, lam), plain(p, obs)) == 0.0);
  }
  SECTION("LoRA at init (U = 0) and against explicit per-row weights") {
    auto m = nn::make_actor_critic(make_cfg("lora", 8), kFlight);
    auto p = params(*m);
    CHECK(p["actor.lora_u0"].abs().max().item<float>() == 0.0f);
    for (auto& [name, t] : p)  // perturb everything except U
      if (name.find("lora_u") == std::string::npos) t.add_(torch::randn_like(t) * 0.3);
    CHECK(max_diff(m->action_mean(obs, lam), plain(p, obs)) == 0.0);
    p["actor.lora_u0"].normal_(0.0, 0.5);
    p["actor.lora_u1"].normal_(0.0, 0.5);
    // r = head(trunk(λ)) / n_r, then each row's W_l + U_l diag(r_l) V_lᵀ formed explicitly.
    const torch::Tensor z = torch::tanh(
        torch::linear(torch::tanh(torch::linear(lam, p["trunk.l0.weight"], p["trunk.l0.bias"])),
                      p["trunk.l1.weight"], p["trunk.l1.bias"]));
    const torch::Tensor r = torch::linear(z, p["actor_head.weight"], p["actor_head.bias"]) / 8.0;
    const torch::Tensor mean = m->action_mean(obs, lam);
    for (int64_t i = 0; i < obs.size(0); ++i) {
      torch::Tensor h = obs[i];
      for (int l = 0; l < 2; ++l) {
        const std::string n = std::to_string(l);
        const torch::Tensor w =
            p["actor.l" + n + ".weight"] + p["actor.lora_u" + n]
                                               .mm(torch::diag(r[i].narrow(0, 8 * l, 8)))
                                               .mm(p["actor.lora_v" + n].t());
        h = torch::tanh(torch::mv(w, h) + p["actor.l" + n + ".bias"]);
      }
      const torch::Tensor a = torch::mv(p["actor.out.weight"], h) + p["actor.out.bias"];
      CHECK(max_diff(a, mean[i]) < 1e-5);
    }
  }
}

TEST_CASE("gradients reach trunk, heads, U and V; λ dedup changes nothing", "[nn]") {
  torch::manual_seed(2);
  for (const auto& base :
       {make_cfg("lora", 16, true), make_cfg("film", 16, true), make_cfg("lora", 16)}) {
    INFO(nn::architecture_name(base));
    ModelConfig c = base;
    c.lora_zero_u = false;  // with U = 0 exactly, V's gradient is zero at the first step
    c.dedup_lambda = false;
    ModelConfig cd = c;
    cd.dedup_lambda = true;
    cd.dedup_min_batch = 1;
    auto m = nn::make_actor_critic(c, kFlight);
    auto md = nn::make_actor_critic(cd, kFlight);
    perturb(*m);
    {
      torch::NoGradGuard g;  // same weights in both
      auto p = params(*m), pd = params(*md);
      for (auto& [n, t] : p) pd.at(n).copy_(t);
    }
    const auto [obs, lam] = batch(96);
    const torch::Tensor act = torch::randn({96, 4});
    std::vector<std::map<std::string, torch::Tensor>> grads;
    std::vector<nn::Evaluation> evals;
    for (auto* model : {m.get(), md.get()}) {
      model->zero_grad();
      nn::Evaluation e = model->evaluate(obs, lam, act);
      (e.log_prob.mean() + e.value.pow(2).mean() + 0.1 * e.entropy.mean()).backward();
      std::map<std::string, torch::Tensor> gm;
      for (const auto& p : model->named_parameters()) gm[p.key()] = p.value().grad().clone();
      grads.push_back(gm);
      evals.push_back(e);
    }
    for (const auto& [name, g] : grads[0]) {
      INFO(name);
      CHECK(g.abs().max().item<double>() > 0.0);
      CHECK(max_diff(g, grads[1].at(name)) <= 1e-5 * (1.0 + g.abs().max().item<double>()));
    }
    CHECK(grads[0].count("trunk.l0.weight") == 1);
    // float rounding, relative to the log-density's size (it grows as 1/σ² for these actions)
    const double lp = evals[0].log_prob.abs().max().item<double>();
    CHECK(max_diff(evals[0].log_prob, evals[1].log_prob) < 1e-5 * (1.0 + lp));
    CHECK(max_diff(evals[0].value, evals[1].value) < 1e-5);
  }
  // With U = 0 at init the first gradient reaches U (and V only through it: zero).
  auto m = nn::make_actor_critic(make_cfg("lora", 16), kFlight);
  const auto [obs, lam] = batch(32);
  m->action_mean(obs, lam).pow(2).sum().backward();
  auto p = params(*m);
  CHECK(p["actor.lora_u0"].grad().abs().max().item<double>() > 0.0);
  CHECK(p["actor.lora_v0"].grad().abs().max().item<double>() == 0.0);
}

TEST_CASE("the fused forward + backward equals autograd on every architecture", "[nn]") {
  torch::manual_seed(5);
  // B = 200 with grid λ rows: the hypernetwork runs on the distinct rows (dedup); B = 40 is under
  // dedup_min_batch; B = 300 with continuous λ has more distinct rows than dedup takes.
  struct Case {
    int64_t b;
    bool continuous;
  };
  for (ModelConfig c : all_configs()) {
    INFO(nn::architecture_name(c));
    if (c.spectral_norm) {
      auto m = nn::make_actor_critic(c, kFlight);
      CHECK(!nn::fused_unsupported_reason(*m).empty());
      CHECK_THROWS_AS(nn::FusedActorCritic(*m), Error);
      continue;
    }
    c.lora_zero_u = false;
    auto m = nn::make_actor_critic(c, kFlight);
    perturb(*m);
    REQUIRE(nn::fused_unsupported_reason(*m).empty());
    nn::FusedActorCritic fused(*m);
    for (const Case k : {Case{200, false}, Case{40, false}, Case{300, true}, Case{200, false}}) {
      INFO("B " << k.b << (k.continuous ? " continuous λ" : " grid λ"));
      auto [obs, lam] = batch(k.b);
      if (k.continuous) lam = torch::rand({k.b, kFlight.lam}) * 2 - 1;
      const torch::Tensor g_mean = torch::randn({k.b, kFlight.act});
      const torch::Tensor g_value = torch::randn({k.b});
      const torch::Tensor g_ls = torch::randn({kFlight.act});
      // autograd: L = Σ g_mean ⊙ mean + Σ g_value ⊙ value + Σ g_ls ⊙ log_std
      m->zero_grad();
      auto [mean, value] = m->mean_and_value(obs, lam);
      ((g_mean * mean).sum() + (g_value * value).sum() + (g_ls * m->log_std).sum()).backward();
      std::map<std::string, torch::Tensor> ref;
      for (const auto& p : m->named_parameters()) ref[p.key()] = p.value().grad().clone();
      fused.forward(obs, lam);
      CHECK(max_diff(fused.mean(), mean) < 1e-5);
      CHECK(max_diff(fused.value(), value) < 1e-5);
      for (const auto& p : m->named_parameters()) p.value().mutable_grad().fill_(123.0);
      fused.backward(g_mean, g_value, g_ls);
      for (const auto& p : m->named_parameters()) {
        INFO(p.key());
        const torch::Tensor& r = ref.at(p.key());
        CHECK(r.abs().max().item<double>() > 0.0);  // every parameter's gradient is exercised
        CHECK(max_diff(p.value().grad(), r) <= 1e-5 * (1.0 + r.abs().max().item<double>()));
      }
    }
  }
}

TEST_CASE("Gaussian log-prob and entropy against closed forms", "[nn]") {
  const double log2pi = std::log(2.0 * M_PI);
  const torch::Tensor mean = torch::tensor({{0.0f, 1.0f}});
  const torch::Tensor log_std = torch::tensor({0.0f, std::log(2.0f)});
  const torch::Tensor a = torch::tensor({{1.0f, -1.0f}});
  // N(1; 0, 1) and N(-1; 1, 2): -0.5 - 0.5 log 2π and -0.5 (2/2)² - log 2 - 0.5 log 2π.
  const double want = (-0.5 - 0.5 * log2pi) + (-0.5 - std::log(2.0) - 0.5 * log2pi);
  CHECK(nn::gaussian_log_prob(mean, log_std, a).item<double>() == Approx(want).epsilon(1e-6));
  CHECK(nn::gaussian_entropy(log_std).item<double>() ==
        Approx(1.0 + log2pi + std::log(2.0)).epsilon(1e-6));
}

TEST_CASE("weight files: round trip, rebuild from file, corrupt and missing files", "[nn]") {
  torch::manual_seed(3);
  const auto [obs, lam] = batch(5);
  const std::string path = temp_path("weights.pt");
  for (const auto& cfg : {make_cfg("lora", 16, true, true), make_cfg("mlp")}) {
    auto a = nn::make_actor_critic(cfg, kFlight);
    perturb(*a);
    a->eval();  // (a training-mode forward would advance the spectral-norm power iteration)
    nn::save_weights(*a, path);
    auto b = nn::make_actor_critic(cfg, kFlight);
    b->eval();
    CHECK(max_diff(a->action_mean(obs, lam), b->action_mean(obs, lam)) > 0.0);
    nn::load_weights(*b, path);
    torch::NoGradGuard g;
    CHECK(max_diff(a->action_mean(obs, lam), b->action_mean(obs, lam)) == 0.0);
    CHECK(max_diff(a->value(obs, lam), b->value(obs, lam)) == 0.0);
    const nn::LoadedPolicy p = nn::load_policy(path);
    CHECK(p.model->architecture() == a->architecture());
    CHECK(max_diff(a->action_mean(obs, lam), p.model->action_mean(obs, lam)) == 0.0);
  }
  // Wrong architecture.
  auto film = nn::make_actor_critic(make_cfg("film"), kFlight);
  CHECK_THROWS_AS(nn::load_weights(*film, path), CheckpointError);
  // Missing, truncated, garbage.
  CHECK_THROWS_AS(nn::load_policy(temp_path("does_not_exist.pt")), CheckpointError);
  std::vector<char> bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string bad = temp_path("bad.pt");
  for (size_t keep : {bytes.size() / 2, size_t{10}, size_t{0}}) {
    std::ofstream(bad, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), static_cast<std::streamsize>(keep));
    CHECK_THROWS_AS(nn::load_policy(bad), CheckpointError);
  }
  std::ofstream(bad, std::ios::trunc) << "this is not a weights file\n";
  CHECK_THROWS_AS(nn::load_policy(bad), CheckpointError);
  std::filesystem::remove(path);
  std::filesystem::remove(bad);
}

TEST_CASE("Lipschitz bound: closed form at init, power iteration, empirical ratios", "[nn]") {
  torch::manual_seed(4);
  // At init every hidden layer is √2 times an orthogonal matrix and the head 0.01 times one.
  auto mlp = nn::make_actor_critic(make_cfg("mlp"), kFlight);
  const nn::LipschitzBound b0 =
      nn::lipschitz_bound(mlp->actor_snapshot(), std::vector<float>(6, 0.0f));
  REQUIRE(b0.layer_norms.size() == 3);
  CHECK(b0.layer_norms[0] == Approx(std::sqrt(2.0)).epsilon(1e-5));
  CHECK(b0.layer_norms[1] == Approx(std::sqrt(2.0)).epsilon(1e-5));
  CHECK(b0.layer_norms[2] == Approx(0.01).epsilon(1e-5));
  CHECK(b0.bound == Approx(0.02).epsilon(1e-4));
  // Spectral norm: once power iteration (one step per training forward) has caught up with the
  // perturbed weights, the normalised hidden layers have norm 1.
  auto sn = nn::make_actor_critic(make_cfg("lora", 16, true, true), kFlight);
  perturb(*sn);
  sn->train();
  const auto [obs, lam] = batch(4);
  for (int i = 0; i < 100; ++i) sn->action_mean(obs, lam);
  const nn::LipschitzBound bsn =
      nn::lipschitz_bound(sn->actor_snapshot(), std::vector<float>(6, 0.0f));
  const auto eff0 = sn->actor_snapshot().main;
  CHECK(nn::power_iteration_norm(eff0[0].w, 2000) == Approx(1.0).epsilon(1e-4));
  CHECK(nn::power_iteration_norm(eff0[1].w, 2000) == Approx(1.0).epsilon(1e-4));
  CHECK(bsn.layer_norms.size() == 3);

  for (const auto& cfg : {make_cfg("film", 16, true), make_cfg("lora", 32)}) {
    INFO(nn::architecture_name(cfg));
    ModelConfig c = cfg;
    c.lora_zero_u = false;
    auto m = nn::make_actor_critic(c, kFlight);
    perturb(*m, 0.5);
    const nn::ActorSnapshot s = m->actor_snapshot();
    const auto grid = flight_grid();
    const nn::WorstLipschitz worst = nn::worst_lipschitz_bound(s, grid);
    for (const auto& lam : {grid[0], grid[7], worst.lam}) {
      const nn::LipschitzBound b = nn::lipschitz_bound(s, lam);
      CHECK(b.bound <= worst.bound.bound);
      // An independent algorithm (power iteration) on the same effective matrices; svdvals only
      // checks the float round trip of effective_weights.
      double prod_pi = 1.0;
      const auto eff = nn::effective_weights(s, lam);
      for (size_t l = 0; l < eff.size(); ++l) {
        const double pi = nn::power_iteration_norm(eff[l], 2000);
        const torch::Tensor t = torch::from_blob(const_cast<float*>(eff[l].data.data()),
                                                 {eff[l].rows, eff[l].cols}, torch::kFloat32)
                                    .to(torch::kFloat64);
        CHECK(pi == Approx(b.layer_norms[l]).epsilon(1e-4));
        const double svd = torch::linalg::svdvals(t, c10::nullopt)[0].item<double>();
        CHECK(svd == Approx(b.layer_norms[l]).epsilon(1e-5));
        prod_pi *= pi;
      }
      CHECK(prod_pi == Approx(b.bound).epsilon(1e-3));
      // A true upper bound: no pair of observations (same λ) moves the action more.
      torch::NoGradGuard g;
      const torch::Tensor x = torch::rand({256, 34}) * 2 - 1;
      const torch::Tensor y = x + torch::randn({256, 34}) * 1e-2;
      const torch::Tensor l6 = torch::tensor(lam).unsqueeze(0).expand({256, 6});
      const torch::Tensor ratio =
          (m->action_mean(x, l6) - m->action_mean(y, l6)).norm(2, 1) / (x - y).norm(2, 1);
      CHECK(ratio.max().item<double>() <= b.bound);
      CHECK(ratio.max().item<double>() > 1e-3 * b.bound);  // and not a vacuous one
    }
  }
}

TEST_CASE("FastActor and the double-precision reference equal the torch module", "[nn]") {
  torch::manual_seed(5);
  torch::NoGradGuard g;
  for (ModelConfig c : all_configs()) {
    INFO(nn::architecture_name(c));
    c.lora_zero_u = false;
    auto m = nn::make_actor_critic(c, kFlight);
    perturb(*m);
    m->eval();
    const nn::ActorSnapshot s = m->actor_snapshot();
    nn::FastActor fast(s);
    for (int64_t b : {1, 7, 130}) {
      const auto [obs, lam] = batch(b);
      const torch::Tensor want = m->action_mean(obs, lam);
      torch::Tensor got = torch::empty({b, 4});
      fast.forward(obs.data_ptr<float>(), lam.data_ptr<float>(), static_cast<int>(b),
                   got.data_ptr<float>());
      CHECK(max_diff(got, want) <= 1e-5);
      // Rows do not depend on the batch: each row alone gives bitwise the same result.
      nn::FastActor solo = fast;
      for (int64_t i = 0; i < b; i += 13) {
        float one[4];
        solo.forward(obs[i].data_ptr<float>(), lam[i].data_ptr<float>(), 1, one);
        for (int k = 0; k < 4; ++k) CHECK(one[k] == got[i][k].item<float>());
      }
      double ref[4];
      s.forward_reference(obs[0].data_ptr<float>(), lam[0].data_ptr<float>(), ref);
      for (int k = 0; k < 4; ++k) CHECK(std::abs(ref[k] - want[0][k].item<double>()) <= 1e-5);
    }
  }
  // Continuous λ (flutter-like): more distinct rows than the FastActor cache and the torch dedup
  // hold.
  for (ModelConfig c : {make_cfg("film", 16, true), make_cfg("lora", 32)}) {
    INFO(nn::architecture_name(c));
    auto m = nn::make_actor_critic(c, kFlight);
    perturb(*m);
    const torch::Tensor obs = torch::rand({600, 34}) * 2 - 1;
    const torch::Tensor lam = torch::rand({600, 6}) - 0.5;
    nn::FastActor fast(m->actor_snapshot());
    torch::Tensor got = torch::empty({600, 4});
    for (int pass = 0; pass < 2; ++pass) {  // second pass: cache full and reused
      fast.forward(obs.data_ptr<float>(), lam.data_ptr<float>(), 600, got.data_ptr<float>());
      CHECK(max_diff(got, m->action_mean(obs, lam)) <= 1e-5);
    }
  }
  // Pendulum dims: no λ.
  auto p = nn::make_actor_critic(make_cfg("mlp"), Dims{3, 0, 1});
  perturb(*p);
  const torch::Tensor obs = torch::rand({5, 3});
  torch::Tensor got = torch::empty({5, 1});
  nn::FastActor(p->actor_snapshot())
      .forward(obs.data_ptr<float>(), nullptr, 5, got.data_ptr<float>());
  CHECK(max_diff(got, p->action_mean(obs, torch::Tensor())) <= 1e-5);
}
