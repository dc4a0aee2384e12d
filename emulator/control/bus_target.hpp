// ControlTarget over a real lss::bus::Bus: the only place the control plane
// touches the bus, the servo snapshots and the fault engine.
#pragma once

#include <functional>

#include "emulator/bus/bus.hpp"
#include "emulator/control/target.hpp"

namespace lss::control {

class BusTarget final : public ControlTarget {
 public:
  /// `sync_now_us` advances the bus to the daemon's clock and returns that time
  /// (default: the bus's own now_us(), for virtual-time tests); `changed` is
  /// called after every change made from outside (the daemon reschedules).
  explicit BusTarget(bus::Bus& bus, std::function<TimeUs()> sync_now_us = {}, std::function<void()> changed = {});

  std::string name() const override;
  TimeUs sync_now_us() override;
  std::uint32_t baud() const override;
  bus::BusCounters counters() const override;
  std::vector<ServoView> servos() const override;
  std::vector<ServoView> servos_brief() const override;
  std::size_t servo_count() const override;
  std::optional<std::size_t> slot_of(std::uint8_t id) const override;
  ServoView servo(std::size_t slot) const override;
  void power(std::size_t slot, PowerAction action, TimeUs now_us) override;
  void set_stored_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us) override;
  Environment environment() const override;
  void set_environment(const EnvironmentChange& change, TimeUs now_us) override;
  bus::ActiveFault add_fault(const bus::FaultSpec& spec, TimeUs now_us) override;
  bool remove_fault(const std::string& fault_id, TimeUs now_us) override;
  std::size_t clear_faults(TimeUs now_us) override;
  std::vector<bus::ActiveFault> faults() const override;
  std::optional<RealTimeReport> real_time() const override;
  void host_write(std::span<const std::uint8_t> bytes, TimeUs now_us) override;
  /// Where host_write() goes (the daemon's driver, which also wakes for the
  /// replies); unset: straight onto the bus at its baud (virtual-time tests).
  void set_host_input(std::function<void(std::span<const std::uint8_t>)> input) { host_input_ = std::move(input); }
  const physics::WorldGeometry* world() const override;
  physics::BodyPoses body_poses() const override;
  /// Where real_time() comes from (the daemon's driver); unset: nullopt.
  void set_real_time_source(std::function<RealTimeReport()> source) { real_time_ = std::move(source); }

 private:
  void changed();
  bus::Bus& bus_;
  std::function<TimeUs()> sync_;
  std::function<void()> changed_;
  std::function<RealTimeReport()> real_time_;
  std::function<void(std::span<const std::uint8_t>)> host_input_;
};

}  // namespace lss::control
