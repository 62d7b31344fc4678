// `hyperrl export RUN_OR_CHECKPOINT --out policy.pt`: the deployable TorchScript actor, its plain
// weights file and JSON description. The observation names and scales and the action scaling come
// from the flight task spec of the environment config (the run's config.yaml env: section, or the
// defaults) and its aircraft file.
#include <torch/script.h>
#include <torch/torch.h>

#include <filesystem>
#include <iostream>

#include "commands.h"
#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/export/c_source.h"
#include "hyperrl/export/metadata.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/torchscript_file.h"
#include "hyperrl/rl/trainer.h"

namespace hyperrl::cli {

namespace fs = std::filesystem;

void add_export_command(CLI::App& app) {
  struct Opts {
    std::string target, out, env_file, aircraft, format = "torchscript", prefix = "hyperrl_policy";
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("export", "Export a run's actor as TorchScript + plain weights + JSON");
  sub->add_option("target", o->target, "run directory (its policy.weights) or a weights file")
      ->required();
  sub->add_option("--out", o->out, "TorchScript file to write (default: RUN/policy.pt)");
  sub->add_option("--env", o->env_file,
                  "YAML with the env: section for observation scales (default: the run's "
                  "config.yaml)");
  sub->add_option("--aircraft", o->aircraft, "aircraft YAML (default: env.aircraft)");
  sub->add_option("--format", o->format,
                  "torchscript (a .pt, its weights and JSON) | c (a C99 header and source for a "
                  "flight computer, into the folder --out, default RUN/c; docs/deployment.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"torchscript", "c"}));
  sub->add_option("--prefix", o->prefix,
                  "--format c: the files' name and the functions' prefix (PREFIX_act)")
      ->capture_default_str();
  on_run(sub, [o] {
    const std::string weights = nn::find_policy_weights(o->target);
    // a checkpoint (run/checkpoint.pt) holds the policy's weights too
    nn::LoadedPolicy p = rl::is_checkpoint_file(weights)
                             ? nn::load_policy_bytes(rl::checkpoint_policy_weights(weights),
                                                     "checkpoint '" + weights + "'")
                             : nn::load_policy(weights);
    const fs::path run =
        fs::is_directory(o->target) ? fs::path(o->target) : fs::path(weights).parent_path();
    const std::string out = o->out.empty() ? (run / "policy.pt").string() : o->out;
    const nn::Dims& d = p.model->dims();
    exporter::ExportMetadata meta = exporter::default_metadata(d);  // e.g. Pendulum: no spec
    std::vector<std::vector<float>> lams = {std::vector<float>(d.lam, 0.0f)};
    if (d.obs == env::kObsDim && d.lam == env::kLamDim && d.act == env::kActDim) {
      std::string env_file = o->env_file;
      if (env_file.empty() && fs::is_regular_file(run / "config.yaml"))
        env_file = (run / "config.yaml").string();
      const env::TaskSpec spec = env::flight_task_spec(env_file, o->aircraft);
      meta = exporter::task_metadata(spec);
      lams = spec.failure_grid();
    }
    meta.source = weights;
    if (o->format == "c") {
      const std::string dir = o->out.empty() ? (run / "c").string() : o->out;
      const std::string sha = sha256_hex(read_file(weights, kMaxCheckpointBytes));
      const exporter::CSourcePaths c =
          exporter::export_c(p.model->actor_snapshot(), meta, dir, o->prefix, sha);
      std::cout << "exported " << p.model->architecture() << " from " << weights << " as C99\n"
                << "  header  " << c.header << "\n  source  " << c.source << "\n"
                << "  " << o->prefix << "_act(obs[" << d.obs << "], lam[" << d.lam << "], action["
                << d.act << "]); test/export/c_export.sh checks it against the TorchScript\n";
      return 0;
    }
    const exporter::ExportPaths paths = exporter::export_policy(*p.model, meta, out);

    // Reload and compare with the trained module on a batch drawn from the observation box.
    torch::NoGradGuard no_grad;
    torch::manual_seed(0);
    const torch::Tensor obs = torch::rand({64, d.obs}) * 2 - 1;
    torch::Tensor lam = torch::zeros({64, d.lam});
    for (int64_t i = 0; d.lam > 0 && i < 64; ++i)
      lam[i] = torch::tensor(lams[static_cast<size_t>(i) % lams.size()]);
    torch::jit::Module m = nn::load_torchscript(paths.module);
    torch::Tensor trained = p.model->action_mean(obs, lam);
    if (p.config.action_squash == "tanh") trained = torch::tanh(trained);
    const double diff = (m.forward({obs, lam}).toTensor() - trained).abs().max().item<double>();
    std::cout << "exported " << p.model->architecture() << " from " << weights << "\n"
              << "  TorchScript  " << paths.module
              << "  (reloaded: max |action - trained| = " << diff << ")\n"
              << "  weights      " << paths.weights << "\n"
              << "  description  " << paths.json << "\n";
    if (!(diff <= 1e-5))  // a NaN difference fails too
      throw Error("export: the reloaded module disagrees with the trained policy");
    return 0;
  });
}

}  // namespace hyperrl::cli
