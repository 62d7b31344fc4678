// Aircraft files through the config layer: strict loading, errors with file and line, derived
// constants.
#include "hyperrl/sim/aircraft.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hyperrl/config/config.h"
#include "sim_test_util.h"

using namespace hyperrl::sim;
using Catch::Matchers::Contains;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The surrogate file with one line edited, written to a temporary file.
std::string edited_copy(const std::string& from, const std::string& to) {
  std::string text = read_text(simtest::source_path("configs/aircraft/cz150_surrogate.yaml"));
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  // one name per process: CTest runs each case in its own process, in parallel under -j
  const std::string path = "/tmp/hyperrl_sim_test_aircraft_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("both aircraft files load strictly; derived values are computed once", "[unit][sim]") {
  const Aircraft& ac = simtest::cz150();
  CHECK(ac.p.name == "cz150_surrogate");
  CHECK(ac.p.mass == 5.5);
  CHECK(ac.p.kappa_set.size() == 5);
  CHECK(ac.AR == Approx(2.126 * 2.126 / 0.6794));
  const double G = 0.53 * 1.10 - 0.033 * 0.033;
  CHECK(ac.G == Approx(G));
  CHECK(ac.G3 == Approx(1.10 / G));
  CHECK(ac.G5 == Approx((1.10 - 0.53) / 0.65));
  CHECK(simtest::aerosonde().p.name == "aerosonde_mavsim");
  CHECK(simtest::aerosonde().p.Cl_dA == 0.17);
}

TEST_CASE("a relative aircraft path resolves from any working directory", "[unit][sim]") {
  namespace fs = std::filesystem;
  const fs::path cwd = fs::current_path();
  fs::current_path(fs::temp_directory_path());  // no configs/ here
  const std::string found = find_aircraft_file("configs/aircraft/cz150_surrogate.yaml");
  const std::string missing = find_aircraft_file("configs/aircraft/no_such_airframe.yaml");
  const std::string name = load_aircraft("configs/aircraft/cz150_surrogate.yaml").p.name;
  fs::current_path(cwd);
  CHECK(fs::equivalent(found,
                       fs::path(HYPERRL_SOURCE_DIR) / "configs/aircraft/cz150_surrogate.yaml"));
  CHECK(missing == "configs/aircraft/no_such_airframe.yaml");  // reported under the name given
  CHECK(name == "cz150_surrogate");
  CHECK(find_aircraft_file("/abs/olute.yaml") == "/abs/olute.yaml");
}

TEST_CASE("a missing aircraft parameter is an error with file and line", "[unit][sim]") {
  const std::string path = edited_copy("  Cn_dR: -0.055", "  # Cn_dR removed");
  try {
    load_aircraft(path);
    FAIL("no error");
  } catch (const hyperrl::config::ConfigError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Contains(path));
    CHECK_THAT(msg, Contains("Cn_dR"));
    CHECK_THAT(msg, Contains("line"));
  }
}

TEST_CASE("a wrong or misspelt aircraft parameter is an error with file and line", "[unit][sim]") {
  const std::string bad = edited_copy("  mass: 5.5", "  mass: -5.5");
  CHECK_THROWS_WITH(load_aircraft(bad), Contains("mass") && Contains("line"));
  const std::string typo = edited_copy("  CL_alpha: 4.5", "  CL_alpah: 4.5");
  CHECK_THROWS_WITH(load_aircraft(typo), Contains("CL_alpah") && Contains("CL_alpha"));
  CHECK_THROWS_AS(load_aircraft(simtest::source_path("configs/aircraft/cz150_surrogate.yaml"),
                                {"actuators.n_max=-1"}),
                  hyperrl::config::ConfigError);
}
