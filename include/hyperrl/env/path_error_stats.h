// Running MPE and MaxPE of one episode's path-error series (docs/model.md §8 Termination and
// episode metrics). Plain data: the flight env keeps one per row inside its checkpointed row
// record, and its EpisodeInfo::mpe / maxpe are mean() / max() of it.
#pragma once

#include <algorithm>
#include <cstdint>

namespace hyperrl::env {

/// Sum, maximum and count of the path errors e ≥ 0 (m) added so far; all zero before the first.
class PathErrorStats {
 public:
  void add(double e) {
    sum_ += e;
    max_ = std::max(max_, e);
    ++n_;
  }
  /// Mean path error (MPE), m; 0 for an empty series.
  double mean() const { return n_ > 0 ? sum_ / static_cast<double>(n_) : 0.0; }
  /// Max path error (MaxPE), m; 0 for an empty series.
  double max() const { return max_; }
  int64_t count() const { return n_; }

 private:
  double sum_ = 0.0, max_ = 0.0;
  int64_t n_ = 0;
};

}  // namespace hyperrl::env
