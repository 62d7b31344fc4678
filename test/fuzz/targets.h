// The fuzz targets' bodies: each takes untrusted bytes and must accept them or throw
// hyperrl::Error with a message; any other exception, a crash or a sanitizer report is a bug.
// libFuzzer drives them in the clang build (HYPERRL_FUZZ, tools/fuzz.sh); the default suite runs
// the seed corpora and every crash the fuzzers found (test/data/fuzz/<target>/) through them.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace hyperrl::fuzz {

void experiment_file(
    std::string_view bytes);                 // an experiment file (config::load<ExperimentConfig>)
void overrides(std::string_view bytes);      // lines of --set assignments, then the experiment
void aircraft_file(std::string_view bytes);  // an aircraft file (strict), then the model built
// an experiment file whose anchors and aliases the bytes describe (a graph of lists and maps,
// aliased into junk keys, unknown keys and real fields), then the bytes' tail as more YAML
void yaml_aliases(std::string_view bytes);
void archive(std::string_view bytes);      // core/archive.h: verify, and seal + verify again
void weights(std::string_view bytes);      // nn::load_policy_bytes (torch)
void torchscript(std::string_view bytes);  // nn::load_torchscript_bytes (torch)

/// Runs `target` on `bytes`; returns "" when it accepted them or threw hyperrl::Error, else a
/// description of the other exception that escaped.
std::string run_checked(void (*target)(std::string_view), std::string_view bytes);

}  // namespace hyperrl::fuzz
