// The daemon's log of what servos do: boots, safe-mode entries and exits,
// power. A BusObserver, so each line is written when the bus announces the
// event (no polling). Boots of one wake-up are logged as one line
// ("6 servos booted (IDs 0-5)"): call flush() after each wake-up.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "emulator/bus/bus.hpp"

namespace lss::daemon {

/// "0-5,10": IDs (sorted) as ranges.
std::string ids_text(const std::vector<std::uint8_t>& ids);

class EventLog final : public bus::BusObserver {
 public:
  /// Registers on `bus`; logs to `log` (the "servo" logger).
  EventLog(bus::Bus& bus, std::shared_ptr<spdlog::logger> log);
  ~EventLog() override;
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  bus::EventMask events() const override { return bus::kBootEvents | bus::kSafeModeEvents | bus::kPowerEvents; }
  void on_boot(const bus::BootEvent& e) override;
  void on_safe_mode(const bus::SafeModeEvent& e) override;
  void on_power(const bus::PowerEvent& e) override;
  /// Logs the boots collected since the last call, as one line.
  void flush();

 private:
  void left_safe_mode(std::size_t slot, std::uint8_t id, const char* why);

  bus::Bus& bus_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<std::uint8_t> booted_;
  std::vector<bool> in_safe_mode_;  ///< per slot
};

}  // namespace lss::daemon
