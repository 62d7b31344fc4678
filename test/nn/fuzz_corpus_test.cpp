// The fuzz targets (test/fuzz/targets.h) on their seed corpora and on every input the fuzzers
// ever found (test/data/fuzz/<target>/): each is accepted or refused with a hyperrl::Error, never
// another exception or a crash. The valid seeds must also be accepted, so a target that refuses
// everything cannot pass.
#include <glob.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "../fuzz/targets.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

using namespace hyperrl;
namespace fs = std::filesystem;

namespace {

const std::map<std::string, void (*)(std::string_view)>& targets() {
  static const std::map<std::string, void (*)(std::string_view)> t = {
      {"experiment_file", &fuzz::experiment_file},
      {"overrides", &fuzz::overrides},
      {"yaml_aliases", &fuzz::yaml_aliases},
      {"aircraft_file", &fuzz::aircraft_file},
      {"archive", &fuzz::archive},
      {"weights", &fuzz::weights},
      {"torchscript", &fuzz::torchscript}};
  return t;
}

std::vector<std::string> expand(const std::string& pattern) {
  std::vector<std::string> out;
  glob_t g;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  return out;
}

// target -> files: seeds.txt's globs, then test/data/fuzz/<target>/*.
std::map<std::string, std::vector<std::string>> corpora() {
  const std::string src = HYPERRL_SOURCE_DIR;
  std::map<std::string, std::vector<std::string>> out;
  std::ifstream in(src + "/test/fuzz/seeds.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string target, pattern;
    ls >> target >> pattern;
    for (const auto& f : expand(src + "/" + pattern)) out[target].push_back(f);
  }
  for (const auto& [name, fn] : targets())
    for (const auto& f : expand(src + "/test/data/fuzz/" + name + "/*")) out[name].push_back(f);
  return out;
}

}  // namespace

TEST_CASE("fuzz targets: seed corpora and found inputs give a hyperrl::Error or nothing", "[nn]") {
  const auto c = corpora();
  for (const auto& [name, fn] : targets()) {
    INFO("target " << name);
    REQUIRE(c.count(name) == 1);
    CHECK(c.at(name).size() >= 2);
    for (const auto& f : c.at(name)) {
      INFO(f);
      CHECK(fuzz::run_checked(fn, read_file(f)) == "");
    }
  }
}

TEST_CASE("fuzz targets accept the valid seeds", "[nn]") {
  const std::string src = HYPERRL_SOURCE_DIR;
  for (const auto& f : expand(src + "/experiments/*.yaml")) {
    INFO(f);
    CHECK_NOTHROW(fuzz::experiment_file(read_file(f)));
  }
  CHECK_NOTHROW(fuzz::aircraft_file(read_file(src + "/configs/aircraft/cz150_surrogate.yaml")));
  CHECK_NOTHROW(fuzz::overrides(read_file(src + "/test/data/fuzz/overrides/seed_sections.txt")));
  CHECK_NOTHROW(fuzz::archive(read_file(src + "/models/mlp.pt")));
  CHECK_NOTHROW(fuzz::weights(read_file(src + "/models/film_hc.weights")));
  CHECK_NOTHROW(fuzz::torchscript(read_file(src + "/models/film_hc.pt")));
  CHECK_NOTHROW(
      fuzz::yaml_aliases(read_file(src + "/test/data/fuzz/yaml_aliases/seed_hidden.bin")));
  CHECK_THROWS_AS(fuzz::yaml_aliases(read_file(src + "/test/data/fuzz/yaml_aliases/seed_bomb.bin")),
                  Error);  // 9^12 nodes: refused by the expansion bound, not walked
  // and refuse a broken one with a message
  CHECK_THROWS_AS(fuzz::overrides(read_file(src + "/test/data/fuzz/overrides/seed_bad.txt")),
                  Error);
}
