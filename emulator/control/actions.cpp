// Logged actions of the control plane (see actions.hpp).
#include "emulator/control/actions.hpp"

#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "emulator/control/json.hpp"

namespace lss::control {

namespace {
std::shared_ptr<spdlog::logger>& installed_logger() {
  static std::shared_ptr<spdlog::logger> logger;
  return logger;
}
}  // namespace

void set_control_logger(std::shared_ptr<spdlog::logger> logger) { installed_logger() = std::move(logger); }

std::shared_ptr<spdlog::logger> control_logger() {
  if (installed_logger()) return installed_logger();
  if (auto existing = spdlog::get("control")) return existing;
  try {
    return spdlog::stderr_color_mt("control");
  } catch (const spdlog::spdlog_ex&) {
    return spdlog::get("control");  // created concurrently by the daemon
  }
}

std::string describe(const bus::FaultSpec& spec) {
  const auto& info = bus::fault_kind_info(spec.kind);
  std::ostringstream out;
  out << info.name;
  if (spec.servo) out << " servo " << int(*spec.servo);
  else out << " bus";
  Json j = to_json(bus::ActiveFault{"", spec, 0, std::nullopt}, 0);
  for (const auto& p : info.params) out << ' ' << p.name << '=' << dump(j[std::string(p.name)]);
  if (spec.probability != 1.0) out << " probability=" << spec.probability;
  if (spec.duration_us) out << " for " << *spec.duration_us / 1000 << " ms";
  return out.str();
}

bus::ActiveFault add_fault_logged(ControlTarget& target, const bus::FaultSpec& spec, TimeUs now_us, std::string_view source) {
  bus::ActiveFault f = target.add_fault(spec, now_us);
  control_logger()->info("[{}] fault {} added at {} us by {}: {}", target.name(), f.id, now_us, source, describe(f.spec));
  return f;
}

bool remove_fault_logged(ControlTarget& target, const std::string& fault_id, TimeUs now_us, std::string_view source) {
  bool removed = target.remove_fault(fault_id, now_us);
  if (removed) control_logger()->info("[{}] fault {} removed at {} us by {}", target.name(), fault_id, now_us, source);
  return removed;
}

std::size_t clear_faults_logged(ControlTarget& target, TimeUs now_us, std::string_view source) {
  auto before = target.faults();
  std::size_t n = target.clear_faults(now_us);
  std::string ids;
  for (const auto& f : before) ids += (ids.empty() ? "" : ",") + f.id;
  control_logger()->info("[{}] {} fault(s) cleared at {} us by {}{}{}", target.name(), n, now_us, source,
                         ids.empty() ? "" : ": ", ids);
  return n;
}

void set_stored_mode_logged(ControlTarget& target, std::size_t slot, std::int32_t rc_mode, TimeUs now_us,
                            std::string_view source) {
  target.set_stored_mode(slot, rc_mode, now_us);
  control_logger()->info("[{}] stored mode {} for slot {} at {} us by {} (in force after the next power cycle or RESET)",
                         target.name(), servo_mode_name(rc_mode), slot, now_us, source);
}

void power_logged(ControlTarget& target, std::size_t slot, PowerAction action, TimeUs now_us, std::string_view source) {
  target.power(slot, action, now_us);
  control_logger()->info("[{}] power {} of slot {} at {} us by {}", target.name(), power_action_name(action), slot, now_us, source);
}

void environment_logged(ControlTarget& target, const EnvironmentChange& change, TimeUs now_us, std::string_view source) {
  target.set_environment(change, now_us);
  Environment env = target.environment();
  control_logger()->info("[{}] environment at {} us by {}: supply {} mV, ambient {} dC", target.name(), now_us, source,
                         env.supply_mv, env.ambient_dc);
}

}  // namespace lss::control
