// Logging of the daemon: spdlog to stderr, one named logger per subsystem,
// all sharing one sink and one level.
#pragma once

#include <memory>
#include <string>

#include <spdlog/logger.h>

namespace lss::daemon {

/// Sets up the shared stderr sink and the level ("info", "debug", ...). Call once.
void setup_logging(const std::string& level);
/// The logger of a subsystem, registered with spdlog (spdlog::get(name) finds it).
std::shared_ptr<spdlog::logger> subsystem_logger(const std::string& name);

}  // namespace lss::daemon
