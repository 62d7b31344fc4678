# Two test binaries, so that only the torch tests pay libtorch's 0.55 s start-up:
#   hyperrl_tests        core, config, sim, env (plain C++); one CTest entry per test case
#   hyperrl_torch_tests  nn, rl, eval, export; one CTest entry per tag group
find_package(Catch2 2 REQUIRED)
include(Catch)

file(GLOB HYPERRL_FAST_TESTS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/core/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/config/*_test.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/sim/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/env/*_test.cpp)
add_executable(hyperrl_tests main_test.cpp ${HYPERRL_FAST_TESTS})
target_link_libraries(hyperrl_tests PRIVATE hyperrl_env hyperrl_sim hyperrl_config hyperrl_core Catch2::Catch2)
target_compile_definitions(hyperrl_tests PRIVATE HYPERRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(hyperrl_tests TEST_PREFIX "fast." PROPERTIES LABELS fast)
# Golden replay: the hidden recorder case writes a trajectory, tools/env_replay.py recomputes it.
add_test(NAME env.golden_replay COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/env/replay.sh
         $<TARGET_FILE:hyperrl_tests> ${PROJECT_SOURCE_DIR})
set_tests_properties(env.golden_replay PROPERTIES LABELS "env;fast")

# The CLI on every invalid config fixture: exact message and a non-zero exit.
add_test(NAME cli.invalid_configs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/invalid_configs.sh $<TARGET_FILE:hyperrl>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/config_invalid)
set_tests_properties(cli.invalid_configs PROPERTIES LABELS "cli;fast")
add_test(NAME cli.trim_grid COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/trim_grid.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.trim_grid PROPERTIES LABELS "cli;fast")
add_test(NAME cli.episode_seed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/episode_seed.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.episode_seed PROPERTIES LABELS "cli;fast")
add_test(NAME cli.help COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/help.sh $<TARGET_FILE:hyperrl>)
add_test(NAME cli.bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.blas COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/blas.sh $<TARGET_FILE:hyperrl>)
add_test(NAME cli.full_disk COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/full_disk.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.defaults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/defaults.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.help cli.bad_input cli.blas cli.full_disk cli.defaults
                     PROPERTIES LABELS "cli;fast")
# The C export of every shipped policy, compiled -std=c99 -pedantic -Werror, against Python's
# TorchScript forward of its .pt (docs/deployment.md).
add_test(NAME export.c_source COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/export/c_export.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(export.c_source PROPERTIES LABELS "export;fast")
# The same C on an emulated Cortex-M4F (QEMU mps2-an386); skipped (77) without the toolchain.
add_test(NAME export.cortex_m COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/export/cortex_m.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(export.cortex_m PROPERTIES LABELS "export;embedded" SKIP_RETURN_CODE 77)
# RESULTS.md's tables re-derived from the committed per-episode data (docs/results/data/), and the
# C++ evaluation's Table I against that independent re-derivation.
add_test(NAME docs.results_tables COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/results_tables.py check)
set_tests_properties(docs.results_tables PROPERTIES LABELS "docs;fast")
# Data-parallel training over loopback: 2 ranks against 1 process, resume, lost ranks (≈ 40 s;
# the limit leaves room for the ASan build, several times slower).
add_test(NAME cli.distributed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/distributed.sh
         $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.distributed PROPERTIES LABELS "cli;dist" TIMEOUT 1200 RUN_SERIAL ON)
# A real one-node SLURM (slurmctld + slurmd as root, loopback) running the two SLURM examples
# (≈ 20 s). Not in the default suite: `ctest -L cluster` (.ci/run runs it); skipped (77) without
# slurm-wlm or root.
add_test(NAME cluster.slurm COMMAND bash ${PROJECT_SOURCE_DIR}/tools/slurm_local.sh $<TARGET_FILE:hyperrl>)
set_tests_properties(cluster.slurm PROPERTIES LABELS "cluster" TIMEOUT 600 RUN_SERIAL ON
                     SKIP_RETURN_CODE 77)

# The Python module (docs/python.md) with Debian's interpreter, and the installed CMake package
# (docs/cmake_package.md) used by a project outside the tree.
if(HYPERRL_PYTHON)
  add_test(NAME python.module
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py
                   ${CMAKE_BINARY_DIR}/python $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
  add_test(NAME python.examples
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/examples.sh ${Python3_EXECUTABLE}
                   ${CMAKE_BINARY_DIR}/python $<TARGET_FILE:hyperrl> ${PROJECT_SOURCE_DIR})
  # the front ends' contract always; Gymnasium's and SB3's conformity where they are importable
  add_test(NAME python.frontends
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_frontends.py
                   ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(python.module python.examples python.frontends PROPERTIES LABELS
                       "python;fast")
endif()
add_test(NAME package.cmake_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cmake_consumer.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(package.cmake_consumer PROPERTIES LABELS "package;fast")

if(HYPERRL_FUZZ)
  add_subdirectory(fuzz)
endif()

file(GLOB HYPERRL_TORCH_TESTS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/nn/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/rl/*_test.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/eval/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/export/*_test.cpp)
if(NOT HYPERRL_TORCH_TESTS)
  return()
endif()
add_executable(hyperrl_torch_tests main_test.cpp ${HYPERRL_TORCH_TESTS} fuzz/targets.cpp
                                   fuzz/targets_torch.cpp)
target_link_libraries(hyperrl_torch_tests PRIVATE hyperrl_tasks hyperrl_eval hyperrl_export hyperrl_rl hyperrl_env
                                                  hyperrl_sim hyperrl_nn Catch2::Catch2)
target_compile_definitions(hyperrl_torch_tests PRIVATE HYPERRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       HYPERRL_BINARY="$<TARGET_FILE:hyperrl>")
hyperrl_torch_pch(hyperrl_torch_tests)
# One process per tag group (torch start-up is 0.55 s). A group is registered only when some test
# file carries its tag, so no CTest entry can pass by running nothing. [slow] has its own label.
set(HYPERRL_TORCH_TAGS "")
foreach(f ${HYPERRL_TORCH_TESTS})
  file(READ ${f} content)
  foreach(tag nn export rl eval e2e slow)
    string(FIND "${content}" "[${tag}]" pos)
    if(NOT pos EQUAL -1)
      list(APPEND HYPERRL_TORCH_TAGS ${tag})
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES HYPERRL_TORCH_TAGS)
foreach(tag ${HYPERRL_TORCH_TAGS})
  if(tag STREQUAL "slow")
    add_test(NAME torch.slow COMMAND hyperrl_torch_tests "[slow]" --reporter compact)
    set_tests_properties(torch.slow PROPERTIES LABELS "slow")
  else()
    add_test(NAME torch.${tag} COMMAND hyperrl_torch_tests "[${tag}]~[slow]" --reporter compact)
    set_tests_properties(torch.${tag} PROPERTIES LABELS "torch;${tag}")
  endif()
endforeach()
# Debian's serial OpenBLAS, the libblas.so.3 install_deps selects, is built without locking: two
# threads in GEMM at once corrupt each other's results (measured: 3-9 of 80 PPO updates). hyperrl
# never calls BLAS from two threads at once, but torch.rl's world tests run two ranks in one
# process: they run on the thread-safe pthread build, one thread (install_deps installs it).
set(HYPERRL_PTHREAD_BLAS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread)
if(TEST torch.rl AND EXISTS ${HYPERRL_PTHREAD_BLAS}/libblas.so.3)
  set_tests_properties(torch.rl PROPERTIES ENVIRONMENT
                       "LD_LIBRARY_PATH=${HYPERRL_PTHREAD_BLAS};OPENBLAS_NUM_THREADS=1")
endif()

