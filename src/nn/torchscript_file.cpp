// TorchScript files: checked bytes, then torch::jit::load from memory.
#include "hyperrl/nn/torchscript_file.h"

#include <sstream>

#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

namespace hyperrl::nn {

torch::jit::Module load_torchscript(const std::string& path) {
  return load_torchscript_bytes(read_file(path, kMaxPolicyFileBytes),
                                "TorchScript file '" + path + "'");
}

torch::jit::Module load_torchscript_bytes(const std::string& bytes, const std::string& what) {
  verify_archive(bytes, what);
  try {
    std::istringstream in(bytes);
    return torch::jit::load(in);
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    throw CheckpointError("cannot load " + what + ": " + msg.substr(0, msg.find('\n')));
  } catch (const std::exception& e) {
    // e.g. the TorchScript compiler's error on damaged code in an unsealed (pre-seal) file, whose
    // deflated code records the layout check cannot CRC (found by fuzz_torchscript)
    const std::string msg = e.what();
    throw CheckpointError("cannot load " + what +
                          " (corrupt code record?): " + msg.substr(0, msg.find('\n')));
  }
}

}  // namespace hyperrl::nn
