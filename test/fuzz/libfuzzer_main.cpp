// libFuzzer entry point of one target, chosen at compile time (-DHYPERRL_FUZZ_TARGET=name).
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bug =
      hyperrl::fuzz::run_checked(&hyperrl::fuzz::HYPERRL_FUZZ_TARGET,
                                 std::string_view(reinterpret_cast<const char*>(data), size));
  if (!bug.empty()) {
    std::fprintf(stderr, "hyperrl fuzz: %s\n", bug.c_str());
    std::abort();  // libFuzzer saves the input as a crash
  }
  return 0;
}
