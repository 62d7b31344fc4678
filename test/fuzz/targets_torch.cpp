// Fuzz target bodies of the torch loaders (see targets.h). The checkpoint loader reads its bytes
// with the same verify_archive and the same LibTorch archive reader as torchscript().
#include <torch/script.h>

#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/torchscript_file.h"
#include "targets.h"

namespace hyperrl::fuzz {

void weights(std::string_view bytes) {
  (void)nn::load_policy_bytes(std::vector<char>(bytes.begin(), bytes.end()), "fuzz.weights");
}

void torchscript(std::string_view bytes) {
  (void)nn::load_torchscript_bytes(std::string(bytes), "fuzz.pt");
}

}  // namespace hyperrl::fuzz
