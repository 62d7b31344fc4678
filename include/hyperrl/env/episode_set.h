// Which episodes a batch runs. An episode is named by exactly one key, an EpisodeSet and an index
// in it: episode k of {protocol, seed} draws every random stream from Rng(seed, k) (and its failure
// history from the protocol), so two runs that fly the same set fly the same episodes, whatever
// their batch size or thread count. The configs build sets (EnvConfig::eval_set,
// rl::TrainEvalConfig::validation_set, rl::RunConfig::train_set); nothing else holds a seed of one.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>

namespace hyperrl::env {

/// The training mixture, or one of the fixed evaluation protocols.
enum class Protocol : int32_t { kTrain = 0, kStatic = 1, kFlutter = 2, kNominal = 3 };
/// "train", "static", "flutter", "nominal"; parse throws hyperrl::Error on anything else.
std::string to_string(Protocol p);
Protocol parse_protocol(const std::string& name);

/// Episodes first, first + 1, ..., first + count − 1 of the set {protocol, seed} (count −1:
/// unbounded, the training stream). Row r of a batch of N rows runs first + r + jN, j = 0, 1, ...
/// A batch that is one share of a larger one (a rank of a data-parallel world) runs the rows
/// [row_base, row_base + N) of a batch of `world_rows`: row r runs first + row_base + r +
/// j·world_rows, so episode k runs where it would in the whole batch, whatever the split.
struct EpisodeSet {
  Protocol protocol = Protocol::kTrain;
  uint64_t seed = 1;
  int64_t first = 0;
  int64_t count = -1;
  int64_t row_base = 0;    // this batch's first row in the whole batch
  int64_t world_rows = 0;  // rows of the whole batch; 0: this batch is the whole batch

  bool bounded() const { return count >= 0; }
  /// The set holding only episode `k` of this one (same protocol and seed).
  EpisodeSet single(int64_t k) const { return {protocol, seed, k, 1}; }
  /// This set continued at episode `next`: the same protocol and seed, and of a bounded set what
  /// is left of it (count 0 once `next` is past its end).
  EpisodeSet from(int64_t next) const {
    EpisodeSet s = *this;
    if (bounded()) s.count = std::max<int64_t>(0, first + count - next);
    s.first = next;
    return s;
  }
  /// This set as rows [row_base, row_base + n) of a batch of `world_rows` rows.
  EpisodeSet shard(int64_t base, int64_t rows) const {
    EpisodeSet s = *this;
    s.row_base = base;
    s.world_rows = rows;
    return s;
  }
  /// The episode that row `row` of a batch of `rows` rows starts as its `started`-th (from 0).
  int64_t episode_of(int64_t row, int64_t started, int64_t rows) const {
    return first + row_base + row + started * (world_rows > 0 ? world_rows : rows);
  }
  /// True when episode `index` is past the end of a bounded set.
  bool past_end(int64_t index) const { return bounded() && index >= first + count; }
  /// "static seed 20240601 episodes [0, 1000)" (for messages and logs).
  std::string describe() const;
};

}  // namespace hyperrl::env
