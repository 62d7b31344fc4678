// Which episodes a batch runs. An episode is named by exactly one key, an EpisodeSet and an index
// in it: episode k of {protocol, seed} draws every random stream from Rng(seed, k) (and its failure
// history from the protocol), so two runs that fly the same set fly the same episodes, whatever
// their batch size or thread count. The configs build sets (EnvConfig::eval_set,
// rl::TrainEvalConfig::validation_set, rl::RunConfig::train_set); nothing else holds a seed of one.
#pragma once

#include <cstdint>
#include <string>

namespace hyperrl::env {

/// The training mixture, or one of the fixed evaluation protocols.
enum class Protocol : int32_t { kTrain = 0, kStatic = 1, kFlutter = 2, kNominal = 3 };
/// "train", "static", "flutter", "nominal"; parse throws hyperrl::Error on anything else.
std::string to_string(Protocol p);
Protocol parse_protocol(const std::string& name);

/// Episodes first, first + 1, ..., first + count − 1 of the set {protocol, seed} (count −1:
/// unbounded, the training stream). Row r of a batch runs first + r + jN, j = 0, 1, ...
struct EpisodeSet {
  Protocol protocol = Protocol::kTrain;
  uint64_t seed = 1;
  int64_t first = 0;
  int64_t count = -1;

  bool bounded() const { return count >= 0; }
  /// The set holding only episode `k` of this one (same protocol and seed).
  EpisodeSet single(int64_t k) const { return {protocol, seed, k, 1}; }
  /// "static seed 20240601 episodes [0, 1000)" (for messages and logs).
  std::string describe() const;
};

}  // namespace hyperrl::env
