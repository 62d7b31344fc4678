// The study's statistics (docs/statistics.md): Table I with bootstrap intervals, paired
// differences against the MLP and against the same episode without its failure, and a verdict on
// each of the paper's claims. Plain C++ over evaluated episodes (metrics.h) and the crossed
// bootstrap (stats.h); `hyperrl report` writes what this returns.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hyperrl/eval/metrics.h"
#include "hyperrl/eval/stats.h"

namespace hyperrl::eval {

/// Markdown and CSV of the study's statistics.
struct StudyTables {
  std::string intervals_md, intervals_csv;        // Table I cells with 95 % intervals
  std::string paired_md, paired_csv;              // variant − MLP on the same episodes
  std::string failure_md, failure_csv;            // failure − nominal, same episode, per λ̄
  std::string claims_md, claims_csv;              // the paper's claims: verdict and interval
  std::string conditioning_md, conditioning_csv;  // λ shown as nominal − the true λ, same episodes
  std::vector<std::string> warnings;              // cells left out (e.g. seeds on different sets)
};

/// `records` labelled by run (seeds of a variant are the runs whose variant_of() agrees);
/// `lipschitz_worst` the worst-λ Lipschitz bound of each run, by run label (claim 4; may be empty);
/// `nominal_lambda` the same runs evaluated with λ replaced by the nominal vector (`hyperrl eval
/// --lambda nominal`; empty: no conditioning table).
StudyTables study_tables(const std::vector<EpisodeRecord>& records,
                         const std::map<std::string, double>& lipschitz_worst,
                         const BootstrapOptions& options = {},
                         const std::vector<EpisodeRecord>& nominal_lambda = {});

/// The paper's selection ("the top performing policy for each architecture") beside all seeds.
struct Selection {
  std::map<std::string, std::string> chosen;  // variant -> its selected run
  std::string md, csv;  // per variant and Table I cell: the selected run and all runs, intervals
  std::vector<std::string> warnings;
};

/// Selects, per variant of `reported`, the run with the lowest mean MaxPE over its `validation`
/// episodes (every protocol there pooled; a tie goes to the first run label) and tabulates the
/// static, flutter (all actuators, rudder) and nominal cells of `reported` for that run alone
/// (interval over episodes) and for all runs (seeds and episodes). The validation episodes must be
/// another set than the reported ones (the caller checks the sets' seeds). Throws Error when a run
/// has no validation episodes or the runs of a variant flew different validation sets.
Selection select_on_validation(const std::vector<EpisodeRecord>& reported,
                               const std::vector<EpisodeRecord>& validation,
                               const BootstrapOptions& options = {});

}  // namespace hyperrl::eval
