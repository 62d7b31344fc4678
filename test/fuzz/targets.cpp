// Fuzz target bodies without torch (see targets.h).
#include "targets.h"

#include <exception>
#include <typeinfo>

#include "experiment.h"  // src/cli, through hyperrl_tasks
#include "hyperrl/config/config.h"
#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/sim/aircraft.h"

namespace hyperrl::fuzz {

void experiment_file(std::string_view bytes) {
  const config::Document doc = config::Document::parse(std::string(bytes), "fuzz.yaml");
  (void)config::load<cli::ExperimentConfig>(doc);
}

void overrides(std::string_view bytes) {
  config::Document doc = config::Document::parse("run:\n  name: fuzz\n", "fuzz.yaml");
  size_t at = 0;
  while (at <= bytes.size()) {
    const size_t nl = std::min(bytes.find('\n', at), bytes.size());
    doc.set(std::string(bytes.substr(at, nl - at)));
    at = nl + 1;
  }
  (void)config::load<cli::ExperimentConfig>(doc);
}

void aircraft_file(std::string_view bytes) {
  const config::Document doc = config::Document::parse(std::string(bytes), "fuzz_aircraft.yaml");
  const sim::Aircraft ac(config::load<sim::AircraftParams>(doc, /*strict=*/true));
  (void)sim::stall_point(ac);
}

void archive(std::string_view bytes) {
  const ArchiveCheck c = verify_archive(bytes, "fuzz");
  // What passes must still pass once sealed, and sealing is idempotent.
  const std::string sealed = seal_archive(bytes);
  const ArchiveCheck s = verify_archive(sealed, "fuzz (sealed)");
  if (!s.sealed || s.records != c.records || seal_archive(sealed) != sealed)
    throw std::logic_error("seal_archive broke an archive that verify_archive accepted");
}

std::string run_checked(void (*target)(std::string_view), std::string_view bytes) {
  try {
    target(bytes);
  } catch (const Error&) {
    return "";
  } catch (const std::exception& e) {
    return std::string("escaped ") + typeid(e).name() + ": " + e.what();
  } catch (...) {
    return "escaped a non-std exception";
  }
  return "";
}

}  // namespace hyperrl::fuzz
