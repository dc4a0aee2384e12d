// ControlTarget over lss::bus::Bus (see bus_target.hpp).
#include "emulator/control/bus_target.hpp"

#include <stdexcept>

#include "emulator/servo/servo.hpp"

namespace lss::control {
namespace {

std::string_view power_state_name(servo::PowerState s) {
  switch (s) {
    case servo::PowerState::Off: return "off";
    case servo::PowerState::Booting: return "booting";
    case servo::PowerState::Serial: return "serial";
    case servo::PowerState::Rc: return "rc";
    case servo::PowerState::FirmwareUpdate: return "firmware_update";
  }
  return "unknown";
}

}  // namespace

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

ServoView BusTarget::servo(std::size_t slot) const {
  const servo::ServoSnapshot s = bus_.servo(slot).snapshot();
  ServoView v;
  v.slot = slot;
  v.id = s.id;
  v.model = s.model;
  v.serial = s.serial;
  v.powered = s.powered;
  v.power_state = std::string(power_state_name(s.power_state));
  v.mode = s.mode;
  v.status = s.status;
  v.safe_mode_reason = s.safe_mode_reason;
  v.position_ddeg = s.position_ddeg;
  v.target_ddeg = s.target_ddeg;
  v.velocity_ddeg_s = s.velocity_ddeg_s;
  v.current_ma = s.current_ma;
  v.voltage_mv = s.voltage_mv;
  v.temperature_dc = s.temperature_dc;
  v.led = s.led;
  v.session = s.session;
  v.eeprom = s.eeprom;
  return v;
}

std::vector<ServoView> BusTarget::servos() const {
  std::vector<ServoView> out;
  for (std::size_t i = 0; i < bus_.servo_count(); ++i) out.push_back(servo(i));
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
  bus::PowerAction a = action == PowerAction::Off ? bus::PowerAction::Off
                       : action == PowerAction::On ? bus::PowerAction::On
                                                   : bus::PowerAction::Cycle;
  bus_.power(slot, a, now_us);
  changed();
}

void BusTarget::set_stored_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us) {
  bus_.set_stored_rc_mode(slot, rc_mode, now_us);
  changed();
}

Environment BusTarget::environment() const {
  const auto& e = bus_.environment();
  return {e.supply_mv, e.ambient_dc};
}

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
  } catch (const std::invalid_argument& e) {
    // The engine's messages start with the field: "probability: must be ...".
    std::string what = e.what();
    auto colon = what.find(": ");
    if (colon != std::string::npos && colon > 0 && what.find(' ') > colon)
      throw TargetError("field '" + what.substr(0, colon) + "': " + what.substr(colon + 2));
    throw TargetError(what);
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
