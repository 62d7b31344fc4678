// Loading a TorchScript file (an exported policy) with its bytes checked first.
#pragma once

#include <torch/script.h>

#include <string>

namespace hyperrl::nn {

/// Reads a TorchScript file, checks its bytes (core/archive.h: layout, CRC-32s, hyperrl's seal)
/// and only then lets LibTorch load them. Throws hyperrl::CheckpointError for a missing, corrupt
/// or unloadable file.
torch::jit::Module load_torchscript(const std::string& path);
/// The same for bytes already in memory; `what` names them in messages.
torch::jit::Module load_torchscript_bytes(const std::string& bytes, const std::string& what);

}  // namespace hyperrl::nn
