// Applying faults (the kinds are in faults.hpp): targets resolved by ID, steady
// physics/encoder effects, noise bytes, and the public fault API.
#include "emulator/bus/bus_impl.hpp"

#include <stdexcept>

namespace lss::bus {

using namespace detail;

bool Bus::Impl::targets(const FaultRec& f, std::size_t slot) {
  return std::find(f.slots.begin(), f.slots.end(), slot) != f.slots.end();
}

std::vector<std::size_t> Bus::Impl::slots_of_id(std::uint8_t id) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    bool match = slots[i].servo->session_id() == id;
    for (const auto& f : faults)
      if (f.active.spec.kind == FaultKind::DuplicateId && f.active.spec.as_id == id && targets(f, i)) match = true;
    if (match) out.push_back(i);
  }
  return out;
}

ActiveFault Bus::Impl::add_fault(const FaultSpec& spec) {
  validate_fault_spec(spec, config.baud);
  FaultRec rec;
  if (spec.servo) {
    for (std::size_t i = 0; i < slots.size(); ++i)
      if (slots[i].servo->session_id() == *spec.servo) rec.slots.push_back(i);
    if (rec.slots.empty()) throw FieldError("servo", "no servo with ID " + std::to_string(*spec.servo) + " on the bus");
  } else {
    for (std::size_t i = 0; i < slots.size(); ++i) rec.slots.push_back(i);
  }
  rec.number = next_fault_number++;
  rec.active.id = "f" + std::to_string(rec.number);
  rec.active.spec = spec;
  rec.active.added_us = now_us();
  if (spec.duration_us) rec.active.expires_us = rec.active.added_us + *spec.duration_us;
  if (spec.kind == FaultKind::Noise) rec.next_noise = now + ticks(1'000'000) / spec.bytes_per_s;
  faults.push_back(rec);
  reapply(rec.slots);
  announce_fault(rec.active, FaultChange::Added);
  return rec.active;
}

bool Bus::Impl::remove_fault(std::string_view id, FaultChange change) {
  auto it = std::find_if(faults.begin(), faults.end(), [&](const FaultRec& f) { return f.active.id == id; });
  if (it == faults.end()) return false;
  std::vector<std::size_t> affected = it->slots;
  const bool was_duplicate = it->active.spec.kind == FaultKind::DuplicateId;
  announce_fault(it->active, change);
  faults.erase(it);
  if (was_duplicate)
    for (std::size_t i : affected) set_alias(i, std::nullopt);
  reapply(affected);
  return true;
}

void Bus::Impl::reapply(const std::vector<std::size_t>& affected) {
  for (std::size_t i : affected) {
    bool blocked = false;
    double torque = slots[i].direct_torque_mnm, heat = 0.0;
    std::int32_t offset = 0;
    for (const auto& f : faults) {
      if (!targets(f, i)) continue;
      const auto& sp = f.active.spec;
      if (sp.kind == FaultKind::Block) blocked = true;
      if (sp.kind == FaultKind::ExternalTorque) torque += sp.torque_mnm;
      if (sp.kind == FaultKind::Heat) heat += sp.watts;
      if (sp.kind == FaultKind::EncoderOffset) offset += sp.offset_ddeg;
    }
    plant->set_blocked(i, blocked);
    plant->set_external_torque_mnm(i, torque);
    plant->set_extra_heat_w(i, heat);
    slots[i].servo->set_encoder_offset_ddeg(offset);
  }
}

void Bus::Impl::emit_noise(FaultRec& f) {
  // The rate is in virtual time (bytes per second of the wall clock, also under fast timing).
  // One source sends one byte at a time: at the host's present baud a byte lasts
  // 10 bits, so a host at a lower baud than the bus's limits it further (the
  // fault's limit is the bus baud's capacity). Overlapping bytes of one source
  // would also cost a collision check each against every other byte in flight.
  const Ticks interval =
      std::max({Ticks{1}, ticks(1'000'000) / f.active.spec.bytes_per_s, wire_ticks(1, host_baud)});
  f.next_noise += interval;
  if (!rng.chance(f.active.spec.probability)) return;
  Tx tx;
  tx.seq = next_tx_seq++;
  tx.source = -static_cast<int>(f.number);
  tx.start = now;
  tx.baud = host_baud;
  tx.bytes.assign(1, static_cast<char>(rng.below(256)));  // tx.absorbed stays empty until needed (finish_byte)
  ++counters.noise_bytes;
  line.push_back(std::move(tx));
}

ActiveFault Bus::add_fault(const FaultSpec& spec, TimeUs now_us) {
  advance_to(now_us);
  ActiveFault added = impl_->add_fault(spec);
  impl_->announce({.kind = InputKind::AddFault, .fault = &added.spec, .fault_id = added.id});
  return added;
}

bool Bus::remove_fault(std::string_view id, TimeUs now_us) {
  advance_to(now_us);
  const bool removed = impl_->remove_fault(id);
  impl_->announce({.kind = InputKind::RemoveFault, .fault_id = id});
  return removed;
}

void Bus::clear_faults(TimeUs now_us) {
  advance_to(now_us);
  while (!impl_->faults.empty()) impl_->remove_fault(std::string(impl_->faults.front().active.id));
  impl_->announce({.kind = InputKind::ClearFaults});
}

std::vector<ActiveFault> Bus::faults() const {
  std::vector<ActiveFault> out;
  for (const auto& f : impl_->faults) out.push_back(f.active);
  return out;
}

}  // namespace lss::bus
