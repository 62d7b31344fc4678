// End to end through the binary: the quick experiment trains two iterations and writes policy.pt;
// `hyperrl export` writes a copy from policy.weights; both TorchScript files give the same actions
// on a batch of observations and failure vectors (exactly: same weights, same ops), agree with the
// C++ policy of policy.weights within 1e-6, carry the task spec's metadata, and fly ([e2e]).
#include <sys/wait.h>
#include <torch/script.h>
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>

#include "hyperrl/env/task_spec.h"
#include "hyperrl/nn/actor_critic.h"

using namespace hyperrl;
namespace fs = std::filesystem;

#ifdef HYPERRL_BINARY
namespace {
int run(const std::string& args, const std::string& log) {
  const std::string cmd = std::string("cd ") + HYPERRL_SOURCE_DIR + " && " + HYPERRL_BINARY + " " +
                          args + " > " + log + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

TEST_CASE("the quick experiment trains, its policy.pt and an exported copy act alike, both fly",
          "[e2e]") {
  const fs::path dir = fs::temp_directory_path() / ("hyperrl_e2e_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path run_dir = dir / "quick";
  // Train the built-in quick experiment (no file) for two iterations; it writes policy.pt.
  REQUIRE(run("train --iterations 2 --set run.out_dir=" + dir.string() +
                  " --set ppo.eval_every=2 --set eval.episodes=4",
              (dir / "train.log").string()) == 0);
  for (const char* f :
       {"config.yaml", "progress.csv", "checkpoint.pt", "policy.weights", "policy.pt"})
    CHECK(fs::exists(run_dir / f));
  const fs::path exported = dir / "exported.pt";
  REQUIRE(run("export " + run_dir.string() + " --out " + exported.string(),
              (dir / "export.log").string()) == 0);

  // A batch of observations in the normalised box and every λ of the task's failure grid.
  const env::TaskSpec spec = env::flight_task_spec((run_dir / "config.yaml").string());
  const auto grid = spec.failure_grid();
  const int64_t batch = 96;
  torch::manual_seed(21);
  const torch::Tensor obs = torch::rand({batch, spec.obs_dim()}) * 2 - 1;
  torch::Tensor lam = torch::zeros({batch, spec.lam_dim()});
  for (int64_t i = 0; i < batch; ++i)
    lam[i] = torch::tensor(grid[static_cast<std::size_t>(i) % grid.size()]);
  torch::NoGradGuard no_grad;
  torch::jit::Module trained = torch::jit::load((run_dir / "policy.pt").string());
  torch::jit::Module copy = torch::jit::load(exported.string());
  const torch::Tensor a = trained.forward({obs, lam}).toTensor();
  const torch::Tensor b = copy.forward({obs, lam}).toTensor();
  REQUIRE(a.sizes() == b.sizes());
  CHECK(a.size(1) == spec.act_dim());
  CHECK((a - b).abs().max().item<double>() == 0.0);  // tolerance 0: same weights, same script
  const nn::LoadedPolicy lp = nn::load_policy((run_dir / "policy.weights").string());
  CHECK((a - lp.model->action_mean(obs, lam)).abs().max().item<double>() <= 1e-6);
  // Both carry the task spec's layout.
  for (torch::jit::Module* m : {&trained, &copy}) {
    const auto names = m->attr("obs_names").toListRef();
    REQUIRE(names.size() == spec.obs.size());
    for (std::size_t j = 0; j < names.size(); ++j)
      CHECK(names[j].toStringRef() == spec.obs[j].name);
    const auto scales = m->attr("action_scales").toDoubleList();
    REQUIRE(scales.size() == spec.act.size());
    for (std::size_t j = 0; j < scales.size(); ++j) CHECK(scales.get(j) == spec.act[j].scale);
  }

  // Both TorchScript files fly a few static episodes.
  CHECK(run("eval " + (run_dir / "policy.pt").string() + " " + exported.string() +
                " --protocol static --episodes 4 --rows 4 --no-traces --out " +
                (dir / "eval").string(),
            (dir / "eval.log").string()) == 0);
  CHECK(fs::exists(dir / "eval" / "episodes.csv"));
  fs::remove_all(dir);
}
#endif
