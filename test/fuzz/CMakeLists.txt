# libFuzzer targets (clang only: tools/fuzz.sh configures build-fuzz with clang++-14 and
# HYPERRL_FUZZ=ON; every library is then built with -fsanitize=fuzzer-no-link,address,undefined).
# CTest label "fuzz": each target runs for HYPERRL_FUZZ_SECONDS on its seed corpus (seeds.txt and
# test/data/fuzz/<target>/); a crash input is kept under build-fuzz/fuzz-crashes/ and must become a
# regression fixture in test/data/fuzz/<target>/.
set(HYPERRL_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under CTest")
set(HYPERRL_FUZZ_TARGETS experiment_file overrides yaml_aliases aircraft_file archive weights
                          torchscript)
add_custom_target(fuzz_targets)
add_library(hyperrl_fuzz_bodies OBJECT targets.cpp targets_torch.cpp)  # compiled once for all seven
target_link_libraries(hyperrl_fuzz_bodies PUBLIC hyperrl_tasks hyperrl_rl hyperrl_nn hyperrl_env
                                                 hyperrl_sim hyperrl_config hyperrl_core)
foreach(t ${HYPERRL_FUZZ_TARGETS})
  add_executable(fuzz_${t} libfuzzer_main.cpp)
  target_compile_definitions(fuzz_${t} PRIVATE HYPERRL_FUZZ_TARGET=${t})
  target_link_libraries(fuzz_${t} PRIVATE hyperrl_fuzz_bodies)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets fuzz_${t})
  add_test(NAME fuzz.${t}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:fuzz_${t}> ${t}
                   ${PROJECT_SOURCE_DIR} ${HYPERRL_FUZZ_SECONDS} ${CMAKE_BINARY_DIR}/fuzz)
  set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz)
endforeach()
