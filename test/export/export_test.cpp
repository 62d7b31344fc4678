// TorchScript export: the module built in C++ gives the C++ policy's actions for every
// architecture, survives save + torch::jit::load, carries its attributes, and Python's
// torch.jit.load (Debian's /usr/bin/python3) plus an independent numpy forward of the plain weights
// file agree ([export]).
#include <torch/script.h>
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>

#include "hyperrl/core/error.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/eval/protocol.h"
#include "hyperrl/export/metadata.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"

using namespace hyperrl;
namespace fs = std::filesystem;

namespace {

// The flight task's spec (default config), sizes and Λ_train failure grid (env/task_spec.h).
const env::TaskSpec& flight_spec() {
  static const env::TaskSpec spec = env::flight_task_spec("");
  return spec;
}
const nn::Dims kFlight{env::kObsDim, env::kLamDim, env::kActDim};
const std::vector<std::vector<float>>& flight_grid() {
  static const auto grid = flight_spec().failure_grid();
  return grid;
}

nn::ModelConfig make_cfg(const std::string& kind, int rank = 16, bool hc = false, bool sn = false) {
  nn::ModelConfig c;
  c.kind = kind;
  c.lora_rank = rank;
  c.hyper_critic = hc;
  c.spectral_norm = sn;
  c.lora_zero_u = false;
  return c;
}

std::shared_ptr<nn::ActorCriticImpl> trained_like(const nn::ModelConfig& c,
                                                  const nn::Dims& d = kFlight) {
  auto m = nn::make_actor_critic(c, d);
  torch::NoGradGuard g;
  for (auto& p : m->parameters()) p.add_(torch::randn_like(p) * 0.3);
  m->eval();
  return m;
}

std::pair<torch::Tensor, torch::Tensor> batch(int64_t b, const nn::Dims& d = kFlight) {
  const auto grid = flight_grid();
  torch::Tensor obs = torch::rand({b, d.obs}) * 2 - 1;
  torch::Tensor lam = torch::zeros({b, d.lam});
  for (int64_t i = 0; i < b; ++i)
    for (int k = 0; k < d.lam; ++k) lam[i][k] = grid[(i * 5) % grid.size()][k];
  return {obs, lam};
}

fs::path temp_dir() {
  fs::path p = fs::temp_directory_path() / "hyperrl_export_test";
  fs::create_directories(p);
  return p;
}

void write_rows(std::ostream& o, const torch::Tensor& t) {
  o << "[";
  for (int64_t i = 0; i < t.size(0); ++i) {
    o << (i ? ", [" : "[");
    for (int64_t k = 0; k < t.size(1); ++k)
      o << (k ? ", " : "") << std::setprecision(9) << t[i][k].item<float>();
    o << "]";
  }
  o << "]";
}

}  // namespace

TEST_CASE("exported TorchScript equals the C++ policy for every architecture", "[export]") {
  torch::manual_seed(11);
  torch::NoGradGuard g;
  const fs::path dir = temp_dir();
  for (const auto& cfg :
       {make_cfg("mlp"), make_cfg("film"), make_cfg("film", 16, true), make_cfg("lora", 8),
        make_cfg("lora", 16), make_cfg("lora", 16, true), make_cfg("lora", 32),
        make_cfg("lora", 48), make_cfg("lora", 64), make_cfg("lora", 16, true, true)}) {
    const std::string arch = nn::architecture_name(cfg);
    INFO(arch);
    auto model = trained_like(cfg);
    exporter::ExportMetadata meta = exporter::task_metadata(flight_spec());
    meta.source = "export_test";
    const exporter::ExportPaths paths =
        exporter::export_policy(*model, meta, (dir / (arch + ".pt")).string());
    CHECK(fs::exists(paths.weights));
    CHECK(fs::exists(paths.json));
    torch::jit::Module loaded = torch::jit::load(paths.module);
    for (int64_t b : {1, 100}) {  // 100 rows: the C++ module deduplicates λ, TorchScript does not
      const auto [obs, lam] = batch(b);
      const torch::Tensor want = model->action_mean(obs, lam);
      const torch::Tensor got = loaded.forward({obs, lam}).toTensor();
      CHECK(got.sizes() == want.sizes());
      CHECK((got - want).abs().max().item<double>() <= 1e-6);
    }
    // The loaded module's weights read back are the snapshot it was built from, exactly.
    nn::ActorSnapshot back;
    REQUIRE(exporter::snapshot_of_torchscript(loaded, &back));
    const nn::ActorSnapshot orig = model->actor_snapshot();
    CHECK(back.architecture == orig.architecture);
    CHECK(back.rank == orig.rank);
    REQUIRE(back.main.size() == orig.main.size());
    for (size_t l = 0; l < orig.main.size(); ++l) {
      CHECK(back.main[l].w.data == orig.main[l].w.data);
      CHECK(back.main[l].b == orig.main[l].b);
    }
    REQUIRE(back.trunk.size() == orig.trunk.size());
    for (size_t l = 0; l < orig.trunk.size(); ++l)
      CHECK(back.trunk[l].w.data == orig.trunk[l].w.data);
    CHECK(back.head.w.data == orig.head.w.data);
    CHECK(back.head.b == orig.head.b);
    REQUIRE(back.lora_u.size() == orig.lora_u.size());
    for (size_t l = 0; l < orig.lora_u.size(); ++l) {
      CHECK(back.lora_u[l].data == orig.lora_u[l].data);
      CHECK(back.lora_v[l].data == orig.lora_v[l].data);
    }
    CHECK(back.log_std == orig.log_std);
    CHECK(loaded.attr("architecture").toStringRef() == arch);
    CHECK(loaded.attr("obs_names").toListRef().size() == static_cast<std::size_t>(env::kObsDim));
    CHECK(loaded.attr("obs_names").toListRef()[env::kObsVa].toStringRef() == "err_va");
    CHECK(loaded.attr("lam_names").toListRef()[env::kLamValR].toStringRef() == "val_R");
    CHECK(loaded.attr("action_scales").toDoubleList().get(3) == flight_spec().act[3].scale);
  }
  // Pendulum-sized MLP (no λ): same signature, lam ignored.
  auto pend = trained_like(make_cfg("mlp"), nn::Dims{3, 0, 1});
  torch::jit::Module m =
      exporter::build_torchscript(pend->actor_snapshot(), exporter::default_metadata(pend->dims()));
  const torch::Tensor obs = torch::rand({4, 3});
  const torch::Tensor none = torch::zeros({4, 0});
  CHECK((m.forward({obs, none}).toTensor() - pend->action_mean(obs, none))
            .abs()
            .max()
            .item<double>() <= 1e-6);
  // A module that build_torchscript did not make is not read as one.
  {
    torch::jit::Module other("Other");
    other.register_parameter("l0_w", torch::zeros({2, 2}), false);
    other.define("def forward(self, obs, lam):\n    return obs\n");
    nn::ActorSnapshot s;
    CHECK_FALSE(exporter::snapshot_of_torchscript(other, &s));
    torch::jit::Module renamed = m.clone();
    renamed.setattr("format", std::string("another-format"));
    CHECK_FALSE(exporter::snapshot_of_torchscript(renamed, &s));
    CHECK(exporter::snapshot_of_torchscript(m, &s));
  }
  // Metadata of the wrong size is refused.
  exporter::ExportMetadata bad = exporter::default_metadata(kFlight);
  bad.obs_scales.pop_back();
  CHECK_THROWS_AS(
      exporter::build_torchscript(trained_like(make_cfg("film"))->actor_snapshot(), bad), Error);
  // A run directory without weights.
  CHECK_THROWS_AS(nn::find_policy_weights(dir.string()), CheckpointError);
}

TEST_CASE("a policy with a non-finite weight is refused and nothing is written", "[export]") {
  torch::manual_seed(12);
  const fs::path dir = temp_dir();
  for (const char* kind : {"mlp", "film"}) {
    INFO(kind);
    auto model = trained_like(make_cfg(kind));
    {
      torch::NoGradGuard g;
      model->parameters().front().view(-1)[3] = std::numeric_limits<float>::quiet_NaN();
    }
    const fs::path out = dir / (std::string(kind) + "_nan.pt");
    try {
      exporter::export_policy(*model, exporter::task_metadata(flight_spec()), out.string());
      FAIL("a NaN policy was exported");
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Catch::Matchers::Contains("non-finite"));
    }
    CHECK_FALSE(fs::exists(out));
  }
  fs::remove_all(dir);
}

TEST_CASE("Python torch.jit.load and a numpy forward of the plain weights agree", "[export]") {
  torch::manual_seed(12);
  torch::NoGradGuard g;
  const fs::path dir = temp_dir();
  const std::string script = std::string(HYPERRL_SOURCE_DIR) + "/tools/check_torchscript.py";
  REQUIRE(fs::exists("/usr/bin/python3"));
  nn::ModelConfig squashed = make_cfg("film", 16, true);
  squashed.action_squash = "tanh";
  for (const auto& cfg :
       {make_cfg("mlp"), make_cfg("film", 16, true), make_cfg("lora", 48), squashed}) {
    const std::string arch = nn::architecture_name(cfg) + "_" + cfg.action_squash;
    INFO(arch);
    auto model = trained_like(cfg);
    if (cfg.action_squash == "tanh") {  // a mean beyond ±1: tanh and the env's clip differ there
      torch::NoGradGuard ng;
      for (auto& p : model->named_parameters())
        if (p.key().find("out") != std::string::npos || p.key().find("head") != std::string::npos)
          p.value().mul_(8.0);
    }
    const auto paths = exporter::export_policy(*model, exporter::default_metadata(model->dims()),
                                               (dir / ("py_" + arch + ".pt")).string());
    const auto [obs, lam] = batch(37);
    const torch::Tensor mean = model->action_mean(obs, lam);
    const torch::Tensor want = cfg.action_squash == "tanh" ? torch::tanh(mean) : mean;
    if (cfg.action_squash == "tanh") REQUIRE(mean.abs().max().item<double>() > 1.5);
    // the C++ evaluation flies the export with the same actions (through its weights' forward)
    {
      auto policy = eval::load_policy(paths.module);
      const int n = static_cast<int>(obs.size(0));
      std::vector<float> got(static_cast<std::size_t>(n) * model->dims().act);
      policy->act(obs.contiguous().data_ptr<float>(), lam.contiguous().data_ptr<float>(), n,
                  got.data());
      const torch::Tensor g = torch::from_blob(got.data(), {n, model->dims().act});
      CHECK((g - want).abs().max().item<double>() < 2e-5);
    }
    const fs::path io = dir / ("py_" + arch + "_io.json");
    {
      std::ofstream o(io);
      o << "{\"obs\": ";
      write_rows(o, obs);
      o << ", \"lam\": ";
      write_rows(o, lam);
      o << ", \"expected\": ";
      write_rows(o, want);
      o << "}\n";
    }
    // The expected values are written with 9 significant digits (float32 round-trips exactly).
    const std::string cmd =
        "/usr/bin/python3 " + script + " " + paths.module + " --io " + io.string() + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    std::string out;
    char buf[512];
    while (fgets(buf, sizeof buf, p)) out += buf;
    const int status = pclose(p);
    INFO(out);
    CHECK(status == 0);
  }
}

#ifdef HYPERRL_BINARY
namespace {
// Runs the hyperrl binary; returns (exit status, stdout+stderr).
std::pair<int, std::string> run_cli(const std::string& args) {
  const std::string cmd =
      std::string("cd ") + HYPERRL_SOURCE_DIR + " && " + HYPERRL_BINARY + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}
}  // namespace

TEST_CASE("hyperrl info prints Table IV; export and fly a run's policy", "[e2e]") {
  for (const auto& [file, count] :
       std::vector<std::pair<std::string, std::string>>{{"mlp", "13,897"},
                                                        {"film_hc", "31,510"},
                                                        {"lora16_hc", "23,958"},
                                                        {"lora64", "33,645"}}) {
    const auto [status, out] = run_cli("info experiments/" + file + ".yaml");
    INFO(out);
    CHECK(status == 0);
    CHECK(out.find(count + " SB3-equivalent; paper Table IV " + count + " (equal)") !=
          std::string::npos);
    CHECK(out.find("Lipschitz bound") != std::string::npos);
  }
  CHECK(run_cli("info experiments/does_not_exist.yaml").first == 2);

  // A run directory holding policy.weights -> export -> fly the exported file.
  torch::manual_seed(13);
  const fs::path run = temp_dir() / "run_lora16";
  fs::create_directories(run);
  auto model = trained_like(make_cfg("lora", 16));
  {
    torch::NoGradGuard g;
    for (auto& p : model->parameters())
      p.mul_(0.0);  // the trim policy: zero actions, flies the path
  }
  nn::save_weights(*model, (run / "policy.weights").string());
  const auto [st, out] =
      run_cli("export " + run.string() + " --out " + (run / "deploy.pt").string());
  INFO(out);
  REQUIRE(st == 0);
  CHECK(fs::exists(run / "deploy.weights.bin"));
  CHECK(fs::exists(run / "deploy.json"));
  torch::jit::Module m = torch::jit::load((run / "deploy.pt").string());
  CHECK(m.attr("obs_scales").toDoubleList().get(0) != 1.0);  // real scales from the env config
  const auto [fst, fout] =
      run_cli("fly " + (run / "deploy.pt").string() + " --scenario flutter --episode 2 --trace " +
              (run / "trace.csv").string());
  INFO(fout);
  CHECK(fst == 0);
  CHECK(fout.find("MaxPE") != std::string::npos);
  CHECK(fs::file_size(run / "trace.csv") > 1000);
  CHECK(run_cli("export " + (temp_dir() / "nowhere").string()).first == 2);
}
#endif
