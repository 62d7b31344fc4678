// Evaluation metrics and the paper's tables (Table I, the data of Fig. 2) from per-episode records.
// Plain C++: the protocols that fly the episodes live in protocol.h; this file only aggregates.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "hyperrl/env/vec_env.h"

namespace hyperrl::eval {

/// One evaluated episode: the env's summary of it (env::EpisodeInfo, whose `index` is the
/// episode's index within the protocol's fixed set) and who flew it on which set.
struct EpisodeRecord : env::EpisodeInfo {
  std::string policy;    // policy label (run or file name)
  std::string protocol;  // "static", "flutter", "nominal"

  /// A non-finite state, an airspeed out of range or an absurd state before the time limit.
  bool diverged() const { return env::is_divergence(cause); }
  bool ground() const { return cause == "ground"; }
};

/// The record of a finished episode flown by `policy` on a `protocol` set (the one place an
/// env::EpisodeInfo becomes an EpisodeRecord: `hyperrl eval` and the Python module use it).
EpisodeRecord record_of(const env::EpisodeInfo& info, const std::string& policy,
                        const std::string& protocol);

/// Table I cell group: one policy × protocol × actuator.
struct Summary {
  int64_t episodes = 0;
  double mpe_mean = 0.0;     // average MPE, m
  double maxpe_mean = 0.0;   // average MaxPE, m
  double maxpe_worst = 0.0;  // worst-case MaxPE, m
  double maxpe_sd = 0.0;     // sample standard deviation of MaxPE (n − 1), m
  int64_t divergences = 0;
  int64_t departures = 0;  // episodes flagged as departed
  int64_t ground = 0;      // episodes that ended on the ground
  // command smoothness of δE, δA, δR: means over the episodes that have it (NaN: none)
  double rate_rms[3] = {NAN, NAN, NAN};  // mean rate_rms_*, rad/s
  double hf_share[3] = {NAN, NAN, NAN};  // mean hf_share_*, -
};

/// Key of a summary: (policy, protocol, actuator).
using SummaryKey = std::tuple<std::string, std::string, std::string>;

/// Groups records by (policy, protocol, actuator).
std::map<SummaryKey, Summary> summarise(const std::vector<EpisodeRecord>& records);

/// Average MaxPE per (policy, protocol, actuator, λ̄): the data of the paper's Fig. 2.
struct DeflectionPoint {
  std::string policy, protocol, actuator;
  double lam_bar = 0.0;
  int64_t episodes = 0;
  double maxpe_mean = 0.0;
};
std::vector<DeflectionPoint> maxpe_by_deflection(const std::vector<EpisodeRecord>& records);

/// Per-episode CSV (header: policy,protocol,episode,actuator,lam_bar,mpe,maxpe,diverged,cause,
/// then departed,length and HYPERRL_EPISODE_DIAGNOSTICS in order). The reader also takes any CSV
/// whose header is a shorter prefix of that (9 columns or more: one written before the later
/// diagnostics existed; those read NaN).
std::string episodes_csv(const std::vector<EpisodeRecord>& records);
/// Reads what episodes_csv wrote; throws hyperrl::Error naming the line on malformed input.
std::vector<EpisodeRecord> parse_episodes_csv(const std::string& text, const std::string& name);

/// The paper's Table I: rows policy × actuator, static and flutter side by side.
std::string table1_markdown(const std::map<SummaryKey, Summary>& s);
std::string table1_csv(const std::map<SummaryKey, Summary>& s);
/// Fig. 2 data as CSV.
std::string deflection_csv(const std::vector<DeflectionPoint>& points);

/// "lora16_s2" -> "lora16"; labels without a seed suffix are returned unchanged.
std::string variant_of(const std::string& label);

/// Sorts run or variant labels by their variant's place in the paper's order (mlp, film, film_hc,
/// lora8, lora16, lora16_hc, lora32, lora48, lora64; others after them), keeping the order of ties.
/// Every table lists policies in this order.
void sort_paper_order(std::vector<std::string>& labels);

/// Values over seeds: their mean (NaN when empty), and "mean [min–max]" for tables ("–" when empty,
/// no range for a single value).
struct Spread {
  std::vector<double> v;
  double mean() const;
  std::string md(int prec = 2) const;
};

/// Records relabelled to their variant. Every seed flies the same episode set, so a summary of the
/// pooled records holds, per variant, the mean over seeds (MPE, MaxPE), the worst case over seeds,
/// the SD over all seeds' episodes and the total divergences.
std::vector<EpisodeRecord> pool_seeds(const std::vector<EpisodeRecord>& records);

/// Seed spread per variant: all-actuator average MaxPE of each seed (run) for static and flutter,
/// with the mean over seeds, and the divergences of all seeds. Markdown and CSV.
std::string seed_spread_markdown(const std::vector<EpisodeRecord>& records);
std::string seed_spread_csv(const std::vector<EpisodeRecord>& records);

/// Index of the record with the largest MaxPE for `policy` in `protocol` (-1 if none).
int64_t worst_case(const std::vector<EpisodeRecord>& records, const std::string& policy,
                   const std::string& protocol);

}  // namespace hyperrl::eval
