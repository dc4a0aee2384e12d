// The LSS firmware state machine (see servo.hpp): the public API, power
// states and boot silence, frame dispatch and the control API's snapshot. The
// rest of the firmware is split by concern (see servo_impl.hpp). No clock:
// every entry point takes now_us.
#include "emulator/servo/servo.hpp"

#include <algorithm>

#include "emulator/servo/servo_impl.hpp"
#include "protocol/bauds.hpp"

namespace lss::servo {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

void Servo::Impl::begin_boot(TimeUs now_us) {
  state = PowerState::Booting;
  boot_end_us = now_us + std::max<TimeUs>(0, timing.boot_delay_us);
  pending = Pending::None;
  go_limp();
  target_deg.reset();
}

void Servo::Impl::start_session(TimeUs now_us) {
  boot_end_us = kNever;
  load_eeprom();
  session_from_eeprom();
  safe = SafeReason::None;
  protection.reset();
  clear_stuck();
  ctrl = ControllerState{};
  reduce_turns();
  go_limp();
  target_deg.reset();
  const std::int32_t rc = ee(param::kRcMode);
  rc_mode_in_force = (rc == 1 || rc == 2) ? rc : 0;
  state = rc_mode_in_force != 0 ? PowerState::Rc : PowerState::Serial;
  if (state == PowerState::Serial) {
    if (auto it = eeprom.find(key_of(param::kFirstPosition)); it != eeprom.end())
      move_to(now_us, from_user_ddeg(it->second), MoveOptions{});
  }
  if (event_hook) event_hook({ServoEvent::Kind::BootEnded, now_us, 0});
}

void Servo::Impl::on_frame(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
  last_now_us = now_us;
  if (state != PowerState::Serial || f.spec == nullptr) return;
  if (f.cmd() == Cmd::Confirm) {
    const Pending p = pending;
    pending = Pending::None;
    if (p == Pending::Default) {
      eeprom = factory_image(factory());
      store.save(identity.serial, eeprom);
      begin_boot(now_us);
    } else if (p == Pending::Update) {
      state = PowerState::FirmwareUpdate;  // bootloader: silent until power-cycled
      boot_end_us = kNever;
      go_limp();
      target_deg.reset();
    }
    return;
  }
  pending = Pending::None;  // any other command cancels a pending DEFAULT/UPDATE
  if (f.cmd() == Cmd::Parameter) {
    parameter_command(f, now_us, reply);
    return;
  }
  switch (f.spec->kind) {
    case Kind::Query: answer(f, now_us, reply); return;
    case Kind::Action: act(f, now_us); return;
    case Kind::Config: configure(f); return;
    case Kind::Modifier: return;
  }
}

ServoReadout Servo::Impl::readout() const {
  ServoReadout s;
  s.id = session_id();
  s.serial = identity.serial;
  s.powered = state != PowerState::Off;
  s.power_state = state;
  s.rc_mode = state == PowerState::Rc ? rc_mode_in_force : 0;
  s.status = status(last_now_us);
  s.safe_mode_reason = static_cast<std::int32_t>(safe);
  s.position_ddeg = position_ddeg();
  if (target_deg) s.target_ddeg = round_i32(to_user_ddeg(*target_deg));
  s.velocity_ddeg_s = round_i32(user_velocity_ddeg_s(vel_deg_s()));
  s.current_ma = round_i32(std::fabs(sensors.supply_current_a) * 1000.0);
  s.voltage_mv = round_i32(sensors.bus_voltage_v * 1000.0);
  s.temperature_dc = round_i32(sensors.case_temp_c * 10.0);
  s.winding_dc = round_i32(sensors.winding_temp_c * 10.0);
  s.case_dc = round_i32(sensors.case_temp_c * 10.0);
  s.led = session[param::kLed];
  s.led_blinking = led_blinking(last_now_us);
  s.blink = session[param::kBlink];
  return s;
}

ServoSnapshot Servo::Impl::snapshot() const {
  ServoSnapshot s;
  static_cast<ServoReadout&>(s) = readout();
  s.model = identity.model;
  s.session = session_map(session);
  s.eeprom = eeprom;
  return s;
}

// ------------------------------------------------------------------ Servo

Servo::Servo(ServoIdentity identity, ServoTiming timing, EepromStore& store)
    : impl_(std::make_shared<Impl>(std::move(identity), timing, store)) {
  impl_->load_eeprom();
  impl_->session_from_eeprom();
}

void Servo::power_on(TimeUs now_us) {
  impl_->last_now_us = now_us;
  if (impl_->state != PowerState::Off) return;
  impl_->begin_boot(now_us);
}

void Servo::power_off(TimeUs now_us) {
  Impl& m = *impl_;
  m.last_now_us = now_us;
  m.state = PowerState::Off;
  m.boot_end_us = kNever;
  m.pending = Pending::None;
  m.safe = SafeReason::None;
  m.go_limp();
  m.target_deg.reset();
  clear_session_only(m.session);  // the broadcast slots are lost with the power
  // An unpowered servo measures nothing and draws nothing: its snapshot shows
  // 0 mA, 0 mV, no motion, and the position and temperature it last read.
  m.sensors.supply_current_a = m.sensors.motor_current_a = 0.0;
  m.sensors.bus_voltage_v = 0.0;
  m.sensors.velocity_rad_s = 0.0;
  m.sensors.duty_applied = 0.0;
}

PowerState Servo::power_state() const { return impl_->state; }

bool Servo::addressed_by(std::uint8_t frame_id) const {
  return frame_addresses(frame_id, impl_->session_id(), impl_->alias);
}

void Servo::on_frame(const protocol::Frame& frame, TimeUs now_us, const ReplyFn& reply) {
  if (!addressed_by(frame.id)) return;
  impl_->on_frame(frame, now_us, reply);
}

void Servo::tick(TimeUs now_us) {
  Impl& m = *impl_;
  m.last_now_us = now_us;
  if (m.state == PowerState::Booting && now_us >= m.boot_end_us) m.start_session(now_us);
}

TimeUs Servo::next_deadline_us() const {
  return impl_->state == PowerState::Booting ? impl_->boot_end_us : kNever;
}

physics::DriveCommand Servo::control(const physics::JointReading& sensors, TimeUs now_us, double period_s) {
  return impl_->control(sensors, now_us, period_s);
}

BroadcastSlots Servo::broadcast_slots() const {
  const Impl& m = *impl_;
  if (m.state != PowerState::Serial) return {};
  return {m.session[param::kBroadcastSlotCount], m.session[param::kBroadcastSlot]};
}

std::uint8_t Servo::session_id() const { return impl_->session_id(); }
std::uint32_t Servo::session_baud() const { return static_cast<std::uint32_t>(impl_->session[param::kBaud]); }
const ServoIdentity& Servo::identity() const { return impl_->identity; }

void Servo::set_alias_id(std::optional<std::uint8_t> alias) { impl_->alias = alias; }
void Servo::set_encoder_offset_ddeg(std::int32_t offset_ddeg) { impl_->encoder_offset_ddeg = offset_ddeg; }

ServoSnapshot Servo::snapshot() const { return impl_->snapshot(); }
ServoReadout Servo::readout() const { return impl_->readout(); }
void Servo::set_event_hook(ServoEventFn fn) { impl_->event_hook = std::move(fn); }

void Servo::set_stored_rc_mode(std::int32_t rc_mode) {
  impl_->write_eeprom(param::kRcMode, (rc_mode == 1 || rc_mode == 2) ? rc_mode : 0);
}

const EepromImage& Servo::eeprom() const { return impl_->eeprom; }

}  // namespace lss::servo
