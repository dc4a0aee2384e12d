// EventLog: bus events → log lines of the "servo" logger.
#include "emulator/daemon/event_log.hpp"

#include <algorithm>

#include "emulator/observe/sniff_record.hpp"

namespace lss::daemon {

std::string ids_text(const std::vector<std::uint8_t>& ids) {
  std::string s;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += std::to_string(ids[i]);
    if (j > i) s += "-" + std::to_string(ids[j]);
    i = j + 1;
  }
  return s;
}

EventLog::EventLog(bus::Bus& bus, std::shared_ptr<spdlog::logger> log)
    : bus_(bus), log_(std::move(log)), in_safe_mode_(bus.servo_count(), false) {
  bus_.add_observer(this);
}

EventLog::~EventLog() { bus_.remove_observer(this); }

void EventLog::on_boot(const bus::BootEvent& e) {
  left_safe_mode(e.slot, e.id, "reset");
  booted_.push_back(e.id);
}

void EventLog::on_safe_mode(const bus::SafeModeEvent& e) {
  in_safe_mode_.at(e.slot) = true;
  log_->warn("bus {}: servo ID {} entered safe mode (Q1 = {}: {})", bus_.config().name, e.id, e.reason,
             observe::safe_reason_text(e.reason));
}

void EventLog::on_power(const bus::PowerEvent& e) {
  if (!e.on) left_safe_mode(e.slot, e.id, "powered off");
}

void EventLog::left_safe_mode(std::size_t slot, std::uint8_t id, const char* why) {
  if (!in_safe_mode_.at(slot)) return;
  in_safe_mode_[slot] = false;
  log_->info("bus {}: servo ID {} left safe mode ({})", bus_.config().name, id, why);
}

void EventLog::flush() {
  if (booted_.empty()) return;
  std::sort(booted_.begin(), booted_.end());
  const std::size_t n = booted_.size();
  log_->info("bus {}: {} servo{} booted (ID{} {}), listening", bus_.config().name, n, n == 1 ? "" : "s",
             n == 1 ? "" : "s", ids_text(booted_));
  booted_.clear();
}

}  // namespace lss::daemon
