// Bootstrap intervals for evaluation tables (docs/statistics.md). Plain C++.
//
// An evaluation cell is a grid: one row per seed (training run) of a variant, one column per
// episode of the fixed set, the same episodes in every row. Both are random draws: seeds from the
// training distribution, episodes from the scenario distribution. The bootstrap therefore resamples
// both, rows and columns independently with replacement (a crossed, two-way bootstrap), and reads
// the percentile interval of the statistic over the resamples. Two policies flown on the same
// episode set share their column draw, which is what makes a paired difference sharper than the
// difference of two intervals.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hyperrl::eval {

/// Values of one cell: `seeds` rows × `episodes` columns, row-major.
struct Grid {
  std::size_t seeds = 0, episodes = 0;
  std::vector<double> v;
  double at(std::size_t s, std::size_t k) const { return v[s * episodes + k]; }
  bool empty() const { return seeds == 0 || episodes == 0; }
};

/// A statistic with its bootstrap interval (NaN where there is no data).
struct Estimate {
  double value = 0.0, lo = 0.0, hi = 0.0;
  /// The interval excludes 0 (both ends finite and of one sign).
  bool excludes_zero() const;
};

/// What is computed over the pooled values of a (resampled) grid.
enum class StatKind { mean, sd, quantile };
struct Statistic {
  StatKind kind = StatKind::mean;
  double q = 0.99;  // for quantile (type 7, linear interpolation)
  double operator()(std::vector<double>& values) const;  // reorders `values`
};

struct BootstrapOptions {
  int resamples = 2000;
  double level = 0.95;
  std::uint64_t seed = 20240601;  // every interval is reproducible
  bool resample_seeds = true;     // false: episodes only (one run's uncertainty)
};

/// The statistic of the grid and its percentile interval.
Estimate bootstrap(const Grid& x, const Statistic& f, const BootstrapOptions& o = {});
/// Several statistics from the same resamples (one draw of rows and columns each).
std::vector<Estimate> bootstrap(const Grid& x, const std::vector<Statistic>& fs,
                                const BootstrapOptions& o = {});

/// f(a) − f(b) for two grids over the same episodes (a.episodes == b.episodes, column k of both is
/// episode k): the columns are resampled jointly. `same_seeds`: the rows are the same runs too
/// (a.seeds == b.seeds; e.g. failure − nominal of one variant) and are resampled jointly; otherwise
/// each grid's rows are resampled on their own (two variants).
Estimate bootstrap_difference(const Grid& a, const Grid& b, const Statistic& f, bool same_seeds,
                              const BootstrapOptions& o = {});
std::vector<Estimate> bootstrap_difference(const Grid& a, const Grid& b,
                                           const std::vector<Statistic>& fs, bool same_seeds,
                                           const BootstrapOptions& o = {});

/// How an interval for a difference reads against the direction a claim predicts (sign +1: the
/// difference should be positive, −1: negative).
enum class Verdict { reproduced, refuted, not_separable };
Verdict verdict(const Estimate& d, int predicted_sign);
const char* verdict_name(Verdict v);

/// Seeds per variant at which the interval of a difference would just exclude 0 at the observed
/// effect d. `both` is the interval with seeds and episodes resampled, `episodes_only` the same
/// difference with episodes only (BootstrapOptions::resample_seeds = false). Their squared
/// half-widths split the variance into a seed part, which falls as 1/seeds, and an episode part,
/// which more seeds do not shrink: n = ⌈n₀ (h²_both − h²_ep) / (d² − h²_ep)⌉. Returns −1 when the
/// episode part alone is wider than |d| (more seeds cannot separate it; more episodes might) or d
/// is 0 or not finite. A planning number, not a guarantee.
std::int64_t seeds_to_separate(const Estimate& both, const Estimate& episodes_only,
                               std::size_t seeds_now);

/// "value [lo, hi]" with `prec` decimals.
std::string format_estimate(const Estimate& e, int prec = 2);

}  // namespace hyperrl::eval
