// Servo firmware: EEPROM and session — the factory image, loading and writing
// EEPROM, the generic parameter commands and the hand-written CSR/CFD/CRC.
#include "emulator/servo/servo_impl.hpp"

#include <algorithm>

namespace lss::servo {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

FactoryValues Servo::Impl::factory() const {
  FactoryValues f = spec.factory;
  f[param::kId] = identity.factory_id;
  f[param::kBaud] = static_cast<std::int32_t>(identity.factory_baud);
  return f;
}

void Servo::Impl::load_eeprom() {
  eeprom = fix_up_eeprom(store.load(identity.serial).value_or(EepromImage{}), factory());
}

void Servo::Impl::write_eeprom(std::size_t row, std::int32_t v) {
  eeprom[key_of(row)] = v;
  store.save(identity.serial, eeprom);
}

std::int32_t Servo::Impl::ee(std::size_t row) const {
  auto it = eeprom.find(key_of(row));
  return it == eeprom.end() ? 0 : it->second;
}

void Servo::Impl::configure(const Frame& f) {
  const bool have = f.value.has_value();
  const std::int32_t v = f.value.value_or(0);
  switch (f.cmd()) {
    case Cmd::CMaxSpeedRpm:
      if (have) {
        write_eeprom(param::kMaxSpeed, round_i32(v * kDegSPerRpm * 10.0));
        session[param::kMaxSpeed] = ee(param::kMaxSpeed);
      }
      return;
    case Cmd::CFirstPos:
      if (have) {
        write_eeprom(param::kFirstPosition, v);
      } else {
        eeprom.erase(key_of(param::kFirstPosition));
        store.save(identity.serial, eeprom);
      }
      return;
    case Cmd::CRcMode: write_eeprom(param::kRcMode, (have && (v == 1 || v == 2)) ? v : 0); return;
    default:
      return;
  }
}

void Servo::Impl::parameter_command(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
  const auto row = static_cast<std::size_t>(f.spec->param);
  const protocol::ParamSpec& p = protocol::kParams[row];
  if (f.spec->kind == Kind::Query) {
    // QSLOT1 of a session-only row has no EEPROM value to read: the session's.
    const bool stored = (f.value.value_or(0) == 1 && p.stored) || !p.session;
    reply(protocol::format_reply(session_id(), f.spec->reply, stored ? ee(row) : session[row]),
          now_us + timing.reply_latency_us);
    return;
  }
  std::optional<std::int32_t> v = f.value;
  if (!v && f.spec->kind == Kind::Config && p.config_value == protocol::ValueUse::Optional) v = session[row];
  if (!v || !protocol::param_value_ok(p, *v)) return;
  if (f.spec->kind == Kind::Config) write_eeprom(row, *v);
  if (f.spec->kind == Kind::Action || f.spec->changes_session) session[row] = *v;
}

}  // namespace lss::servo
