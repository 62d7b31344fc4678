# hyperrl: LibTorch-native RL for fault-tolerant fixed-wing flight control.
cmake_minimum_required(VERSION 3.20)
project(hyperrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HYPERRL_NATIVE "Compile the simulator kernels for this CPU (-march=native)" ON)
option(HYPERRL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(HYPERRL_PCH "Precompile <torch/torch.h> once and share it across torch targets" ON)
option(HYPERRL_BUILD_TESTS "Build the Catch2 test binaries" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT HYPERRL_PCH)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})   # ccache and GCC PCH do not combine well (docs/build_and_speed.md §2)
endif()

find_package(Torch 1.13 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)
if(HYPERRL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Flags for the vectorised simulator kernels (docs/build_and_speed.md §1): omp simd + libmvec, no errno; never -ffast-math.
set(HYPERRL_SIMD_FLAGS -fopenmp-simd -fno-math-errno -ffp-contract=off)
if(HYPERRL_NATIVE)
  list(APPEND HYPERRL_SIMD_FLAGS -march=native)
endif()

# One precompiled <torch/torch.h>, shared by every torch target (docs/build_and_speed.md §2).
add_library(hyperrl_pch OBJECT src/core/empty.cpp)
target_link_libraries(hyperrl_pch PUBLIC torch)
if(HYPERRL_PCH)
  target_precompile_headers(hyperrl_pch PRIVATE <torch/torch.h>)
endif()
function(hyperrl_torch_pch target)
  if(HYPERRL_PCH)
    target_precompile_headers(${target} REUSE_FROM hyperrl_pch)
  endif()
endfunction()

configure_file(include/hyperrl/core/version.h.in ${CMAKE_BINARY_DIR}/generated/hyperrl/core/version.h)

add_subdirectory(src/core)
add_subdirectory(src/config)
add_subdirectory(src/sim)
add_subdirectory(src/env)
add_subdirectory(src/nn)
add_subdirectory(src/rl)
add_subdirectory(src/eval)
add_subdirectory(src/export)
add_subdirectory(src/cli)

if(HYPERRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
