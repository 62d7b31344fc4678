// Logging set-up: one call at program start configures spdlog's default logger for all of hyperrl.
#pragma once

#include <string>

namespace hyperrl::log {

/// Configures the default spdlog logger (pattern, level). `level` is one of
/// trace, debug, info, warn, error, off. Safe to call more than once.
void setup(const std::string& level = "info");

}  // namespace hyperrl::log
