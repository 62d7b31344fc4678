// `hyperrl info EXPERIMENT.yaml | RUN_DIR | WEIGHTS`: the paper's Table IV columns for a policy —
// parameter counts (ours and SB3-equivalent), actor FLOPs per forward — and the actor's Lipschitz
// bound (product of exact spectral norms, paper §V-C) at λ = 0 and the largest over the failure
// grid of Λ_train (docs/model.md §5 Scenarios and episode sets), from the flight task spec.
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "commands.h"
#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/analysis.h"
#include "hyperrl/tasks/registry.h"
#include "memory.h"

namespace hyperrl::cli {

namespace {

// Table IV of the paper (SB3-equivalent parameter counts, rounded actor FLOPs).
const std::map<std::string, std::pair<int64_t, const char*>>& table_iv() {
  static const std::map<std::string, std::pair<int64_t, const char*>> t = {
      {"mlp", {13897, "14k"}},    {"film", {23405, "32k"}},      {"film_hc", {31510, "32k"}},
      {"lora16", {19629, "26k"}}, {"lora16_hc", {23958, "26k"}}, {"lora32", {24301, "37k"}},
      {"lora64", {33645, "57k"}}};
  return t;
}

std::string grouped(int64_t n) {
  std::string s = std::to_string(n);
  for (int i = static_cast<int>(s.size()) - 3; i > (n < 0 ? 1 : 0); i -= 3)
    s.insert(static_cast<size_t>(i), ",");
  return s;
}

std::string lam_str(const std::vector<float>& lam) {
  std::ostringstream o;
  o << "[";
  for (size_t i = 0; i < lam.size(); ++i) o << (i ? ", " : "") << lam[i];
  return o.str() + "]";
}

}  // namespace

void add_info_command(CLI::App& app) {
  struct Opts {
    std::string target;
    std::vector<std::string> sets;
    int64_t seed = 1;
    std::vector<int> dims;  // empty: the flight task spec's
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "info",
      "Parameter counts, actor FLOPs and Lipschitz bound of an experiment's or a run's policy");
  sub->add_option("target", o->target,
                  "experiment YAML (reads its model: section; fresh SB3 init), run directory or "
                  "weights file")
      ->required();
  sub->add_option("--set", o->sets, "override a key of the experiment: --set model.lora_rank=32");
  sub->add_option("--seed", o->seed, "torch seed of the fresh initialisation (experiment files)")
      ->capture_default_str();
  sub->add_option("--dims", o->dims,
                  "obs lam act sizes for experiment files (default: the experiment's task's)")
      ->expected(3);
  on_run(sub, [o] {
    std::shared_ptr<nn::ActorCriticImpl> model;
    std::string source;
    const bool yaml = std::filesystem::is_regular_file(o->target) &&
                      (o->target.size() > 5 && (o->target.rfind(".yaml") == o->target.size() - 5 ||
                                                o->target.rfind(".yml") == o->target.size() - 4));
    // The task of the experiment or the run (its config.yaml; a weights file: the flight task's
    // defaults): its spec sizes a fresh policy; the flight task's Λ_train grid bounds Lipschitz.
    std::string exp_file;
    if (yaml)
      exp_file = o->target;
    else if (std::filesystem::is_regular_file(std::filesystem::path(o->target) / "config.yaml"))
      exp_file = (std::filesystem::path(o->target) / "config.yaml").string();
    const tasks::ExperimentConfig exp =
        exp_file.empty() ? tasks::ExperimentConfig{} : tasks::load_experiment(exp_file, o->sets);
    // the flight task's layout once (its Λ_train grid bounds Lipschitz); another task's spec
    std::optional<env::TaskSpec> flight_layout;
    if (exp.run.task == "flight")
      flight_layout = env::flight_task_spec(exp.env, env::load_aircraft(exp.env));
    const env::EnvSpec task = flight_layout ? env::env_spec(*flight_layout) : tasks::task_spec(exp);
    if (yaml) {
      config::Document doc = config::Document::load_file(o->target);
      for (const auto& s : o->sets) doc.set(s);
      nn::ModelConfig cfg;
      config::read(doc, "model", false, [&](config::Visitor& v) { cfg.visit(v); });
      torch::manual_seed(static_cast<uint64_t>(o->seed));
      const nn::Dims d = o->dims.empty() ? nn::Dims{task.obs.dim, task.lam.dim, task.act.dim}
                                         : nn::Dims{o->dims[0], o->dims[1], o->dims[2]};
      MemoryEstimate m;  // the module's parameters, before they are allocated
      m.network = 4.0 * static_cast<double>(nn::count_parameters(cfg, d).real);
      require_memory(m, "info");
      model = nn::make_actor_critic(cfg, d);
      source = "fresh SB3 initialisation, seed " + std::to_string(o->seed);
    } else {
      const std::string path = nn::find_policy_weights(o->target);
      model = nn::load_policy(path).model;
      source = "weights " + path;
    }
    const nn::ModelConfig& cfg = model->config();
    const nn::Dims& dims = model->dims();
    const std::string arch = model->architecture();
    const nn::ParamCount pc = model->parameter_count();
    const int64_t flops = nn::actor_flops(cfg, dims);
    std::cout << o->target << ": " << arch << " (" << source << ")\n";
    std::string paper_params, paper_flops;
    auto it = table_iv().find(arch);
    const bool flight = flight_layout && dims.obs == task.obs.dim && dims.lam == task.lam.dim &&
                        dims.act == task.act.dim;
    if (it != table_iv().end() && flight) {
      paper_params = "; paper Table IV " + grouped(it->second.first) +
                     (it->second.first == pc.sb3_equivalent ? " (equal)" : " (DIFFERENT)");
      paper_flops = " (Table IV: " + std::string(it->second.second) + ")";
    }
    std::printf("  parameters       %s ours, %s SB3-equivalent%s\n", grouped(pc.real).c_str(),
                grouped(pc.sb3_equivalent).c_str(), paper_params.c_str());
    std::printf("  actor FLOPs      %s per forward%s\n", grouped(flops).c_str(),
                paper_flops.c_str());
    model->eval();
    const nn::ActorSnapshot snap = model->actor_snapshot();
    auto norms = [](const nn::LipschitzBound& b) {
      std::ostringstream s;
      for (size_t i = 0; i < b.layer_norms.size(); ++i) s << (i ? " x " : "") << b.layer_norms[i];
      return s.str();
    };
    if (flight) {
      const nn::LipschitzBound at0 = nn::lipschitz_bound(snap, std::vector<float>(dims.lam, 0.0f));
      const auto grid = flight_layout->failure_grid();
      const nn::WorstLipschitz worst = nn::worst_lipschitz_bound(snap, grid);
      std::printf("  Lipschitz bound  %.6g at lambda = 0 (%s)\n", at0.bound, norms(at0).c_str());
      std::printf("                   %.6g max over Lambda_train (%zu vectors), at lambda = %s\n",
                  worst.bound.bound, grid.size(), lam_str(worst.lam).c_str());
    } else {
      const nn::LipschitzBound b = nn::lipschitz_bound(snap, std::vector<float>(dims.lam, 0.0f));
      std::printf("  Lipschitz bound  %.6g (%s)\n", b.bound, norms(b).c_str());
    }
    return 0;
  });
}

}  // namespace hyperrl::cli
