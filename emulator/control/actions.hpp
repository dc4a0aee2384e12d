// The control plane's actions on a bus, shared by the HTTP API and the scenario
// runner: each one logs what it did (spdlog logger "control"), so every fault
// added or removed shows up in the daemon's log whoever asked for it.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <spdlog/logger.h>

#include "emulator/control/target.hpp"

namespace lss::control {

/// The "control" logger (created on first use, sinks to stderr, if the daemon has not made it).
std::shared_ptr<spdlog::logger> control_logger();
/// Uses the daemon's "control" logger (its sink and level) from now on.
void set_control_logger(std::shared_ptr<spdlog::logger> logger);

/// Adds a fault and logs it; `source` says who asked ("api", "scenario entry 3").
bus::ActiveFault add_fault_logged(ControlTarget& target, const bus::FaultSpec& spec, TimeUs now_us, std::string_view source);
/// Removes one fault, logging it; false if there was none with that id.
bool remove_fault_logged(ControlTarget& target, const std::string& fault_id, TimeUs now_us, std::string_view source);
/// Removes every fault, logging it; returns how many.
std::size_t clear_faults_logged(ControlTarget& target, TimeUs now_us, std::string_view source);
/// Power off/on/cycle of a slot, logged.
void power_logged(ControlTarget& target, std::size_t slot, PowerAction action, TimeUs now_us, std::string_view source);
/// The stored operating mode of a slot (the button menu's choice), logged.
void set_stored_mode_logged(ControlTarget& target, std::size_t slot, std::int32_t rc_mode, TimeUs now_us,
                            std::string_view source);
/// Environment change, logged.
void environment_logged(ControlTarget& target, const EnvironmentChange& change, TimeUs now_us, std::string_view source);

/// One-line description of a fault spec for logs and the ctl table ("delay_reply servo 3 delay_ms=20 p=1").
std::string describe(const bus::FaultSpec& spec);

}  // namespace lss::control
