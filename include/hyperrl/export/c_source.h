// The actor as dependency-free C99 for a flight computer (docs/deployment.md): a header and a
// source with the weights as `static const float` arrays and one reentrant function,
//   int PREFIX_act(const float obs[OBS], const float lam[LAM], float action[ACT]);
// no heap, no globals written, libm's tanhf only. The same equations as the TorchScript export
// (nn/snapshot.h), evaluated in float.
#pragma once

#include <string>

#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/snapshot.h"

namespace hyperrl::exporter {

/// The two files export_c writes.
struct CSourcePaths {
  std::string header;  // DIR/PREFIX.h
  std::string source;  // DIR/PREFIX.c
};

/// Writes DIR/PREFIX.h and DIR/PREFIX.c (atomically; DIR is created) for the actor, with the
/// metadata's names and scales as comments and constants and `model_sha256` (the SHA-256 of the
/// file the weights came from) as PREFIX_MODEL_SHA256. PREFIX must be a C identifier. Besides
/// PREFIX_act, the files declare PREFIX_cache and PREFIX_act_cached, which keeps the
/// hypernetwork's output for the last λ in a caller-owned cache (λ changes rarely in flight).
/// Throws hyperrl::Error on a bad prefix or metadata of the wrong size.
CSourcePaths export_c(const nn::ActorSnapshot& actor, const ExportMetadata& meta,
                      const std::string& dir, const std::string& prefix,
                      const std::string& model_sha256);

}  // namespace hyperrl::exporter
