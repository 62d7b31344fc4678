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
option(HYPERRL_PYTHON "Build the Python module (needs pybind11-dev and python3-dev)" ON)
include(GNUInstallDirs)
set(HYPERRL_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python module (relative to the prefix)")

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
if(HYPERRL_PYTHON)
  # Debian's interpreter (the one with python3-numpy and python3-torch), not a pyenv shim on PATH
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG)
  if(NOT pybind11_FOUND OR NOT Python3_FOUND)
    message(STATUS "hyperrl: pybind11 or the Python headers not found; the Python module is not built")
    set(HYPERRL_PYTHON OFF)
  endif()
endif()

add_compile_options(-Wall -Wextra -fno-semantic-interposition)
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
# The plain-C++ libraries are position independent, so the Python module can link them (no semantic
# interposition, above, keeps their calls inlinable as in a PIE build). The torch targets stay PIE:
# they share one precompiled header, which GCC refuses across -fPIC / -fPIE.
set_target_properties(hyperrl_core hyperrl_config hyperrl_sim hyperrl_env hyperrl_metrics
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(HYPERRL_PYTHON)
  add_subdirectory(src/python)
endif()
include(src/install.cmake)

if(HYPERRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
