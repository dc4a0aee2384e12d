// spdlog set-up: one stderr sink, one pattern, a named logger per subsystem.
#include "emulator/daemon/logging.hpp"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace lss::daemon {
namespace {

std::shared_ptr<spdlog::sinks::sink>& shared_sink() {
  static std::shared_ptr<spdlog::sinks::sink> sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  return sink;
}

spdlog::level::level_enum& shared_level() {
  static spdlog::level::level_enum level = spdlog::level::info;
  return level;
}

}  // namespace

void setup_logging(const std::string& level) {
  shared_level() = spdlog::level::from_str(level);
  shared_sink()->set_pattern("%Y-%m-%d %H:%M:%S.%e %-7n %^%-5l%$ %v");
  for (const char* name : {"daemon", "bus", "pty", "tcp", "physics", "servo", "control"}) subsystem_logger(name);
  spdlog::flush_on(spdlog::level::info);
}

std::shared_ptr<spdlog::logger> subsystem_logger(const std::string& name) {
  if (auto l = spdlog::get(name)) return l;
  auto l = std::make_shared<spdlog::logger>(name, shared_sink());
  l->set_level(shared_level());
  l->flush_on(spdlog::level::info);
  spdlog::register_logger(l);
  return l;
}

}  // namespace lss::daemon
