// Fuzz target bodies without torch (see targets.h).
#include "targets.h"

#include <algorithm>
#include <cstdint>
#include <exception>
#include <typeinfo>

#include "hyperrl/config/config.h"
#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/tasks/experiment.h"

namespace hyperrl::fuzz {

void experiment_file(std::string_view bytes) {
  const config::Document doc = config::Document::parse(std::string(bytes), "fuzz.yaml");
  (void)config::load<tasks::ExperimentConfig>(doc);
}

void overrides(std::string_view bytes) {
  config::Document doc = config::Document::parse("run:\n  name: fuzz\n", "fuzz.yaml");
  size_t at = 0;
  while (at <= bytes.size()) {
    const size_t nl = std::min(bytes.find('\n', at), bytes.size());
    doc.set(std::string(bytes.substr(at, nl - at)));
    at = nl + 1;
  }
  (void)config::load<tasks::ExperimentConfig>(doc);
}

void yaml_aliases(std::string_view bytes) {
  // byte 0: anchors (1-16); per anchor: its kind (list or map) and width (0-15), then per entry a
  // scalar or an alias of an earlier anchor; the next byte: where the last anchor sits (the others
  // go under a junk key). Whatever the shape, loading must finish (the expansion bound) and accept
  // or refuse.
  std::size_t at = 0;
  auto next = [&]() -> unsigned {
    return at < bytes.size() ? static_cast<uint8_t>(bytes[at++]) : 0u;
  };
  const unsigned anchors = next() % 16 + 1;
  std::string y, body;
  for (unsigned a = 0; a < anchors; ++a) {
    const unsigned head = next();
    const bool map = (head & 0x10) != 0;
    const unsigned width = head & 0x0F;
    body = "&a" + std::to_string(a) + (map ? " {" : " [");
    for (unsigned k = 0; k < width; ++k) {
      const unsigned e = next();
      const std::string item =
          a > 0 && (e & 0x80) ? "*a" + std::to_string((e & 0x7F) % a) : std::to_string(e % 7);
      body += (k ? ", " : "") + (map ? "k" + std::to_string(k) + ": " : std::string()) + item;
    }
    body += map ? "}" : "]";
    // every anchor but the last under a junk key (refused, but expanded first); the last inline
    if (a + 1 < anchors)
      y += (a == 0 ? "defs:\n" : "") + ("  d" + std::to_string(a) + ": " + body + "\n");
  }
  static const char* const uses[] = {
      "junk: %", "run:\n  name: x\n  extra: %", "model:\n  hidden: %", "env:\n  aircraft_set: %",
      "ppo: %",  "eval:\n  episodes: %"};
  std::string use = uses[next() % (sizeof uses / sizeof uses[0])];
  use.replace(use.find('%'), 1, body);
  y += use + "\n";
  y.append(bytes.substr(std::min(at, bytes.size())));
  const config::Document doc = config::Document::parse(y, "fuzz_aliases.yaml");
  (void)config::load<tasks::ExperimentConfig>(doc);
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
