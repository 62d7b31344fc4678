// Catch2 main shared by both test binaries: the same allocator tuning as the hyperrl executable.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "hyperrl/core/allocator.h"

int main(int argc, char* argv[]) {
  hyperrl::tune_allocator();
  return Catch::Session().run(argc, argv);
}
