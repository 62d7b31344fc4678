// Catch2 main shared by both test binaries.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
