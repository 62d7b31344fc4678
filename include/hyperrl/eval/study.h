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

}  // namespace hyperrl::eval
