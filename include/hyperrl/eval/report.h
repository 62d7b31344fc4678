// `hyperrl report`: the paper's Tables II (HC vs non-HC), III (LoRA rank), IV (complexity) and the
// Lipschitz bounds (§V-C) from run directories and `hyperrl eval` outputs, as Markdown and CSV.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hyperrl/eval/metrics.h"
#include "hyperrl/eval/study.h"

namespace hyperrl::eval {

/// What one run directory says about its policy.
struct RunFacts {
  std::string label;         // the run directory's name (as `hyperrl eval` labels it)
  std::string variant;       // label without a trailing "_s<seed>" (seeds of one variant group)
  std::string architecture;  // "mlp", "film_hc", "lora16", ...
  std::string kind;          // mlp | film | lora
  int lora_rank = 0;         // 0 unless kind lora
  bool hyper_critic = false;
  int64_t params_real = 0, params_sb3 = 0;  // trainable parameters; SB3-equivalent (Table IV)
  int64_t actor_flops = 0;                  // per forward
  double lipschitz_nominal = 0;             // bound at λ = 0
  double lipschitz_worst = 0;               // largest bound over the training λ grid
  int64_t iterations = 0;                   // PPO iterations in progress.csv (0 if absent)
  double seconds_per_iteration = 0;         // wall time / iterations (NaN if absent)
  int64_t timesteps = 0;                    // env steps trained
};

/// Reads a run directory (or a weights / TorchScript-side weights file). Throws CheckpointError.
RunFacts run_facts(const std::string& run_dir);

/// Tables from run facts and evaluated episodes (records may hold several seeds per variant: each
/// cell is then the mean over seeds, followed by the min–max range in brackets).
struct Report {
  std::string table1_md, table1_csv;  // Table I pooled over seeds (pool_seeds), per variant
  std::string seeds_md, seeds_csv;    // seed spread of the all-actuator MaxPE (seed_spread_*)
  std::string fig2_csv;               // Fig. 2 data (MaxPE per actuator and λ̄) pooled over seeds
  std::string table2_md, table2_csv;  // HC vs non-HC under rudder failures
  std::string table3_md, table3_csv;  // LoRA ranks under rudder failures, with Lipschitz bounds
  std::string table4_md, table4_csv;  // parameters, actor FLOPs, training time per iteration
  std::string lipschitz_md, lipschitz_csv;
  StudyTables study;     // intervals, paired differences, claim verdicts (study.h)
  Selection selection;   // the paper's selection on a validation set (empty: none given)
  StudyTables selected;  // the claims on the selected runs alone (empty: none given)
  std::vector<std::string> warnings;  // e.g. a run without episodes in the eval outputs
};
/// `nominal_lambda`: the same runs' episodes flown with λ replaced by the nominal vector (`hyperrl
/// eval --lambda nominal`), for the conditioning table; may be empty. `validation`: the same runs
/// on a validation set disjoint from `records` (select_on_validation); may be empty.
Report make_report(const std::vector<RunFacts>& runs, const std::vector<EpisodeRecord>& records,
                   const BootstrapOptions& bootstrap = {},
                   const std::vector<EpisodeRecord>& nominal_lambda = {},
                   const std::vector<EpisodeRecord>& validation = {});

}  // namespace hyperrl::eval
