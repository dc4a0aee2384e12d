// A ControlTarget in memory for the control plane's unit tests: it records what
// it was asked to do, in virtual time (a test sets now_us).
#pragma once

#include <string>
#include <vector>

#include "emulator/control/target.hpp"

namespace lss::control::testing {

class FakeTarget final : public ControlTarget {
 public:
  explicit FakeTarget(std::string name = "bus0", std::vector<std::uint8_t> ids = {0, 1, 2, 3, 4, 5}) : name_(std::move(name)) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      ServoView v;
      v.slot = i;
      v.id = ids[i];
      v.powered = true;
      v.power_state = servo::PowerState::Serial;
      v.status = 1;
      v.voltage_mv = 12000;
      v.temperature_dc = 250;
      v.session["id"] = ids[i];
      v.eeprom["id"] = ids[i];
      servos_.push_back(v);
    }
  }

  TimeUs now_us = 0;
  std::vector<std::string> log;  ///< "power 2 cycle @1000", "env supply=5200 @..", "add f1 @..", "remove f1 @.."
  bool refuse_next_fault = false;
  std::string host_bytes;  ///< everything host_write() was given
  std::optional<RealTimeReport> real_time_report;  ///< what real_time() returns (nullopt: virtual time)

  std::string name() const override { return name_; }
  TimeUs sync_now_us() override { return now_us; }
  std::uint32_t baud() const override { return 115200; }
  bus::BusCounters counters() const override {
    bus::BusCounters c;
    c.frames_in = 7;
    return c;
  }
  std::vector<ServoView> servos() const override { return servos_; }
  std::optional<std::size_t> slot_of(std::uint8_t id) const override {
    for (const auto& s : servos_)
      if (s.id == id) return s.slot;
    return std::nullopt;
  }
  ServoView servo(std::size_t slot) const override { return servos_.at(slot); }
  void power(std::size_t slot, PowerAction action, TimeUs t) override {
    servos_.at(slot).powered = action != PowerAction::Off;
    log.push_back("power " + std::to_string(slot) + " " + std::string(action == PowerAction::Off ? "off" : action == PowerAction::On ? "on" : "cycle") +
                  " @" + std::to_string(t));
  }
  void set_stored_mode(std::size_t slot, std::int32_t rc_mode, TimeUs t) override {
    log.push_back("mode " + std::to_string(slot) + " " + std::to_string(rc_mode) + " @" + std::to_string(t));
  }
  void host_write(std::span<const std::uint8_t> bytes, TimeUs t) override {
    host_bytes.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    log.push_back("host " + std::to_string(bytes.size()) + " @" + std::to_string(t));
  }
  Environment environment() const override { return env_; }
  void set_environment(const EnvironmentChange& c, TimeUs t) override {
    if (c.supply_mv) env_.supply_mv = *c.supply_mv;
    if (c.ambient_dc) env_.ambient_dc = *c.ambient_dc;
    log.push_back("env supply=" + std::to_string(env_.supply_mv) + " ambient=" + std::to_string(env_.ambient_dc) + " @" + std::to_string(t));
  }
  bus::ActiveFault add_fault(const bus::FaultSpec& spec, TimeUs t) override {
    if (refuse_next_fault) {
      refuse_next_fault = false;
      throw TargetError("engine refused");
    }
    bus::ActiveFault f{"f" + std::to_string(++next_id_), spec, t, std::nullopt};
    if (spec.duration_us) f.expires_us = t + *spec.duration_us;
    faults_.push_back(f);
    log.push_back("add " + f.id + " @" + std::to_string(t));
    return f;
  }
  bool remove_fault(const std::string& id, TimeUs t) override {
    for (auto it = faults_.begin(); it != faults_.end(); ++it)
      if (it->id == id) {
        faults_.erase(it);
        log.push_back("remove " + id + " @" + std::to_string(t));
        return true;
      }
    return false;
  }
  std::size_t clear_faults(TimeUs t) override {
    std::size_t n = faults().size();  // expired ones are already gone
    faults_.clear();
    log.push_back("clear " + std::to_string(n) + " @" + std::to_string(t));
    return n;
  }
  std::optional<RealTimeReport> real_time() const override { return real_time_report; }
  std::vector<bus::ActiveFault> faults() const override {
    std::vector<bus::ActiveFault> out;
    for (const auto& f : faults_)
      if (!f.expires_us || *f.expires_us > now_us) out.push_back(f);
    return out;
  }

 private:
  std::string name_;
  std::vector<ServoView> servos_;
  Environment env_{12000, 250};
  std::vector<bus::ActiveFault> faults_;
  int next_id_ = 0;
};

}  // namespace lss::control::testing
