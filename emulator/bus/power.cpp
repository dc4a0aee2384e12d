// Powering servos off and on, and the environment shared by the bus (supply,
// ambient temperature, a steady external torque).
#include "emulator/bus/bus_impl.hpp"

#include <stdexcept>

namespace lss::bus {

using namespace detail;

void Bus::Impl::set_power(std::size_t i, bool on) {
  Slot& s = slots[i];
  if (on) {
    if (!any_powered()) {
      const Ticks period = ticks(plant->period_us());
      next_physics = ((now + period - 1) / period) * period;
    }
    s.powered = true;
    plant->set_powered(i, true);
    s.servo->power_on(now_us());
    servos_changed();
    announce_power(i, true);
  } else {
    s.powered = false;
    s.servo->power_off(now_us());
    servos_changed();
    plant->set_powered(i, false);
    // A reply being sent is cut where it is; queued ones never start.
    std::erase_if(line, [&](const Tx& tx) { return tx.source == static_cast<int>(i); });
    s.tx_free = 0;
    announce_power(i, false);
  }
}

void Bus::power(std::size_t slot, PowerAction action, TimeUs now_us) {
  if (slot >= impl_->slots.size()) throw std::out_of_range("power: no slot " + std::to_string(slot));
  advance_to(now_us);
  switch (action) {
    case PowerAction::Off:
      if (impl_->slots[slot].powered) impl_->set_power(slot, false);
      break;
    case PowerAction::On:
      if (!impl_->slots[slot].powered) impl_->set_power(slot, true);
      break;
    case PowerAction::Cycle:
      if (impl_->slots[slot].powered) impl_->set_power(slot, false);
      impl_->set_power(slot, true);
      break;
  }
  impl_->announce({.kind = InputKind::Power, .slot = slot, .power = action});
}

std::size_t Bus::power_id(std::uint8_t id, PowerAction action, TimeUs now_us) {
  advance_to(now_us);
  const auto slots = impl_->slots_of_id(id);
  for (std::size_t slot : slots) power(slot, action, now_us);
  return slots.size();
}

bool Bus::powered(std::size_t slot) const { return impl_->slots.at(slot).powered; }

void Bus::set_stored_rc_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us) {
  if (slot >= impl_->slots.size()) throw std::out_of_range("mode: no slot " + std::to_string(slot));
  advance_to(now_us);
  impl_->slots[slot].servo->set_stored_rc_mode(rc_mode);
  impl_->servos_changed();
  impl_->announce({.kind = InputKind::StoredRcMode, .slot = slot, .value = rc_mode});
}

void Bus::set_supply_mv(std::int32_t supply_mv, TimeUs now_us) {
  advance_to(now_us);
  impl_->env.supply_mv = supply_mv;
  impl_->plant->set_supply_mv(supply_mv);
  impl_->announce({.kind = InputKind::SupplyMv, .value = supply_mv});
}

void Bus::set_ambient_dc(std::int32_t ambient_dc, TimeUs now_us) {
  advance_to(now_us);
  impl_->env.ambient_dc = ambient_dc;
  impl_->plant->set_ambient_dc(ambient_dc);
  impl_->announce({.kind = InputKind::AmbientDc, .value = ambient_dc});
}

const Environment& Bus::environment() const { return impl_->env; }

void Bus::set_external_torque_mnm(std::size_t slot, double torque_mnm, TimeUs now_us) {
  if (slot >= impl_->slots.size()) throw std::out_of_range("external torque: no slot " + std::to_string(slot));
  advance_to(now_us);
  impl_->slots[slot].direct_torque_mnm = torque_mnm;
  impl_->reapply({slot});
  impl_->announce({.kind = InputKind::ExternalTorque, .slot = slot, .torque_mnm = torque_mnm});
}

}  // namespace lss::bus
