// ControlTarget over lss::bus::Bus (see bus_target.hpp).
#include "emulator/control/bus_target.hpp"

#include "emulator/servo/servo.hpp"

namespace lss::control {

BusTarget::BusTarget(bus::Bus& bus, std::function<TimeUs()> sync_now_us, std::function<void()> changed)
    : bus_(bus), sync_(std::move(sync_now_us)), changed_(std::move(changed)) {}

void BusTarget::changed() {
  if (changed_) changed_();
}

std::string BusTarget::name() const { return bus_.config().name; }
TimeUs BusTarget::sync_now_us() { return sync_ ? sync_() : bus_.now_us(); }
std::uint32_t BusTarget::baud() const { return bus_.config().baud; }
bus::BusCounters BusTarget::counters() const { return bus_.counters(); }
std::optional<RealTimeReport> BusTarget::real_time() const {
  if (!real_time_) return std::nullopt;
  return real_time_();
}

void BusTarget::host_write(std::span<const std::uint8_t> bytes, TimeUs now_us) {
  if (host_input_) {
    host_input_(bytes);
    return;
  }
  bus_.host_write(bytes, now_us, bus_.config().baud);
  bus_.advance_to(now_us);
}

const physics::WorldGeometry* BusTarget::world() const { return bus_.plant().world(); }

physics::BodyPoses BusTarget::body_poses() const {
  physics::BodyPoses out;
  bus_.plant().body_poses(out);
  return out;
}

ServoView BusTarget::servo(std::size_t slot) const {
  ServoView v;
  static_cast<servo::ServoSnapshot&>(v) = bus_.servo(slot).snapshot();
  v.slot = slot;
  return v;
}

std::vector<ServoView> BusTarget::servos() const {
  std::vector<ServoView> out;
  for (std::size_t i = 0; i < bus_.servo_count(); ++i) out.push_back(servo(i));
  return out;
}

std::vector<ServoView> BusTarget::servos_brief() const {
  std::vector<ServoView> out(bus_.servo_count());
  for (std::size_t i = 0; i < out.size(); ++i) {
    static_cast<servo::ServoReadout&>(out[i]) = bus_.servo(i).readout();
    out[i].model = bus_.config().servos[i].model;
    out[i].slot = i;
  }
  return out;
}

std::size_t BusTarget::servo_count() const { return bus_.servo_count(); }

std::optional<std::size_t> BusTarget::slot_of(std::uint8_t id) const {
  // The servo's own session ID first (a duplicate_id alias also answers to it on the wire).
  for (std::size_t i = 0; i < bus_.servo_count(); ++i)
    if (bus_.servo(i).session_id() == id) return i;
  return std::nullopt;
}

void BusTarget::power(std::size_t slot, PowerAction action, TimeUs now_us) {
  bus_.power(slot, action, now_us);
  changed();
}

void BusTarget::set_stored_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us) {
  bus_.set_stored_rc_mode(slot, rc_mode, now_us);
  changed();
}

Environment BusTarget::environment() const { return bus_.environment(); }

void BusTarget::set_environment(const EnvironmentChange& change, TimeUs now_us) {
  if (change.supply_mv) bus_.set_supply_mv(*change.supply_mv, now_us);
  if (change.ambient_dc) bus_.set_ambient_dc(*change.ambient_dc, now_us);
  changed();
}

bus::ActiveFault BusTarget::add_fault(const bus::FaultSpec& spec, TimeUs now_us) {
  try {
    bus::ActiveFault f = bus_.add_fault(spec, now_us);
    changed();
    return f;
  } catch (const bus::FieldError& e) {
    throw TargetError("field '" + e.field() + "': " + e.reason());
  }
}

bool BusTarget::remove_fault(const std::string& fault_id, TimeUs now_us) {
  bool removed = bus_.remove_fault(fault_id, now_us);
  if (removed) changed();
  return removed;
}

std::size_t BusTarget::clear_faults(TimeUs now_us) {
  std::size_t n = bus_.faults().size();
  bus_.clear_faults(now_us);
  changed();
  return n;
}

std::vector<bus::ActiveFault> BusTarget::faults() const { return bus_.faults(); }

}  // namespace lss::control
