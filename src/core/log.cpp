// spdlog default-logger set-up shared by the CLI and the tests.
#include "hyperrl/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hyperrl/core/error.h"

namespace hyperrl::log {

void setup(const std::string& level) {
  static bool installed = false;
  if (!installed) {
    auto logger = spdlog::stderr_color_mt("hyperrl");
    spdlog::set_default_logger(logger);
    spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    installed = true;
  }
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw Error("unknown log level '" + level + "' (trace, debug, info, warn, error, off)");
  spdlog::set_level(lvl);
}

}  // namespace hyperrl::log
