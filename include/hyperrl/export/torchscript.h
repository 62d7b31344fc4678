// Deployment artefacts of a trained actor: a TorchScript module built in C++
// (register_parameter + define(), loadable by torch::jit::load and Python's torch.jit.load) with
// forward(obs [B, obs], lam [B, lam]) -> action mean [B, act], plus a plain float32 weights file
// and a JSON description beside it, so the model outlives TorchScript. (Namespace
// hyperrl::exporter: `export` is a C++ keyword.)
#pragma once

#include <torch/csrc/jit/api/module.h>

#include <string>
#include <vector>

#include "hyperrl/nn/snapshot.h"

namespace hyperrl::nn {
class ActorCriticImpl;
}

namespace hyperrl::exporter {

/// What the deployed module carries besides weights: the observation layout and scales and the
/// action scaling, so a user can feed it raw measurements.
struct ExportMetadata {
  std::vector<std::string> obs_names;     // [obs] entry names, in observation order
  std::vector<double> obs_scales;         // [obs] raw entry / scale, then clipped to [-1, 1]
  std::vector<std::string> lam_names;     // [lam] failure-vector entry names
  std::vector<std::string> action_names;  // [act] action entry names
  std::vector<double> action_scales;  // [act] s: δ_cmd = δ_ref + clip(a, -1, 1) ⊙ s (SI units)
  std::string source;                 // where the weights came from (run dir, checkpoint)
};

/// Generic metadata for a task without a spec (e.g. Pendulum): names "obs0", "lam0", "act0", ...
/// and scales 1. The flight task's comes from its spec (export/metadata.h).
ExportMetadata default_metadata(const nn::Dims& dims);

/// Builds the TorchScript module for an actor snapshot. Parameters are copies (requires_grad off);
/// attributes: architecture, kind, obs_dim, lam_dim, act_dim, hidden, lora_rank, obs_names,
/// obs_scales, lam_names, action_names, action_scales, log_std, source, format.
/// Throws hyperrl::Error when the metadata sizes do not match the dims.
torch::jit::Module build_torchscript(const nn::ActorSnapshot& actor, const ExportMetadata& meta);

/// The actor snapshot of a module build_torchscript made (or a file of one, loaded): its weights
/// and attributes read back, or false when the module is not one (another format, a parameter
/// missing or of another shape). The snapshot's forward is the module's (the same equations;
/// dedup_min_batch is not read back, it changes no result).
bool snapshot_of_torchscript(const torch::jit::Module& module, nn::ActorSnapshot* out);

/// The TorchScript source of forward() for a snapshot (for the JSON description and debugging).
std::string torchscript_source(const nn::ActorSnapshot& actor);

/// Files written by export_policy.
struct ExportPaths {
  std::string module;   // TorchScript archive (the --out path)
  std::string weights;  // <stem>.weights.bin: float32 little-endian tensors, concatenated
  std::string json;     // <stem>.json: architecture, equations, tensor table, metadata
};

/// Writes the three artefacts for the model's current actor. Throws hyperrl::Error on I/O failure.
ExportPaths export_policy(nn::ActorCriticImpl& model, const ExportMetadata& meta,
                          const std::string& out_path);
ExportPaths export_snapshot(const nn::ActorSnapshot& actor, const ExportMetadata& meta,
                            const std::string& out_path);

}  // namespace hyperrl::exporter
