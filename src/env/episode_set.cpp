// The key of an episode: protocol names and the set's description.
#include "hyperrl/env/episode_set.h"

#include "hyperrl/core/error.h"

namespace hyperrl::env {

std::string to_string(Protocol p) {
  switch (p) {
    case Protocol::kTrain:
      return "train";
    case Protocol::kStatic:
      return "static";
    case Protocol::kFlutter:
      return "flutter";
    case Protocol::kNominal:
      return "nominal";
  }
  return "?";
}

Protocol parse_protocol(const std::string& name) {
  if (name == "train") return Protocol::kTrain;
  if (name == "static") return Protocol::kStatic;
  if (name == "flutter") return Protocol::kFlutter;
  if (name == "nominal") return Protocol::kNominal;
  throw Error("unknown protocol '" + name + "' (expected train, static, flutter or nominal)");
}

std::string EpisodeSet::describe() const {
  std::string s = to_string(protocol) + " seed " + std::to_string(seed) + " episodes [" +
                  std::to_string(first) + ", ";
  s += bounded() ? std::to_string(first + count) + ")" : "...)";
  return s;
}

}  // namespace hyperrl::env
