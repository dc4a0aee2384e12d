// The event loop of a bus: the next deadline among fault expiry, host bytes,
// servo timers, physics periods, noise and reply bytes, run in time order.
#include "emulator/bus/bus_impl.hpp"

namespace lss::bus {

using namespace detail;

void Bus::Impl::consider(Next& n, Ticks at, Ev ev, std::size_t index) {
  // Ties go to the earlier category (Ev order), then the lower index.
  if (at < n.at || (at == n.at && ev < n.ev)) n = {at, ev, index};
}

Ticks Bus::Impl::servo_deadline(std::size_t i) const {
  const TimeUs d = slots[i].servo->next_deadline_us();
  if (d == kNever) return kNeverTicks;
  return ticks(std::max(d, slots[i].last_tick_us + 1));
}

Bus::Impl::Ticks Bus::Impl::earliest_servo() const {
  if (servo_deadlines_dirty) {
    earliest_servo_deadline = kNeverTicks;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      const Ticks d = servo_deadline(i);
      if (d < earliest_servo_deadline) earliest_servo_deadline = d, earliest_servo_slot = i;
    }
    servo_deadlines_dirty = false;
  }
  return earliest_servo_deadline;
}

void Bus::Impl::refresh_listener(std::size_t i) {
  Listener& l = listeners[i];
  l.baud = slots[i].servo->session_baud();
  l.id = slots[i].servo->session_id();
  l.powered = slots[i].powered;
}

void Bus::Impl::set_alias(std::size_t i, std::optional<std::uint8_t> alias) {
  slots[i].servo->set_alias_id(alias);
  listeners[i].alias = alias;
}

void Bus::Impl::servo_changed(std::size_t i) {
  refresh_listener(i);
  if (servo_deadlines_dirty) return;
  const Ticks d = servo_deadline(i);
  if (d < earliest_servo_deadline || (d == earliest_servo_deadline && i < earliest_servo_slot)) {
    earliest_servo_deadline = d;
    earliest_servo_slot = i;
  } else if (i == earliest_servo_slot && d != earliest_servo_deadline) {
    servo_deadlines_dirty = true;  // it held the earliest and moved later: another may hold it now
  }
}

template <class Fn>
void Bus::Impl::each_deadline(Fn&& fn) const {
  for (std::size_t i = 0; i < faults.size(); ++i) {
    if (faults[i].active.expires_us) fn(ticks(*faults[i].active.expires_us), Ev::Expiry, i);
    if (faults[i].next_noise != kNeverTicks) fn(faults[i].next_noise, Ev::Noise, i);
  }
  if (!host_rx.empty()) fn(host_rx.front().at, Ev::HostByte, std::size_t{0});
  if (const Ticks d = earliest_servo(); d != kNeverTicks) fn(d, Ev::Tick, earliest_servo_slot);
  if (any_powered()) fn(next_physics, Ev::Physics, std::size_t{0});
  for (std::size_t i = 0; i < line.size(); ++i) fn(line[i].next_end(), Ev::TxByte, i);
}

Bus::Impl::Next Bus::Impl::next_event() const {
  Next n;
  each_deadline([&](Ticks at, Ev ev, std::size_t index) { consider(n, at, ev, index); });
  return n;
}

Bus::Impl::Ticks Bus::Impl::next_output() const {
  // Only a byte finishing on the line (finish_byte) reaches the host. Every
  // other event can put a transmission on the line, whose first byte ends
  // after it; a host byte only through a servo's reply, which starts a
  // firmware latency after the frame's last byte at the earliest (delay
  // faults only add to it). A physics period never transmits.
  Ticks at = kNeverTicks;
  each_deadline([&](Ticks when, Ev ev, std::size_t) {
    if (ev == Ev::Physics) return;
    if (ev == Ev::HostByte) when += config.reply_latency_us * kTicksPerWireUs;
    at = std::min(at, when);
  });
  return at;
}

TimeUs Bus::Impl::output_run_end_us(TimeUs from_us, TimeUs within_us) const {
  const Ticks from = ticks(from_us), limit = ticks(from_us + within_us);
  Ticks last = from;
  for (const Tx& t : line)
    for (std::size_t k = t.next; k < t.bytes.size() && t.byte_end(k) <= limit; ++k) last = std::max(last, t.byte_end(k));
  return us(last);
}

TimeUs Bus::Impl::next_output_us() const {
  const Ticks at = next_output();
  return at == kNeverTicks ? kNever : us(at);
}

void Bus::Impl::run_physics() {
  const TimeUs t = now_us();
  const double period_s = static_cast<double>(plant->period_us()) * 1e-6;
  physics::Plant& settled = plant->settled();  // one wait for a step in flight, not two per servo
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (!slots[i].powered) continue;
    settled.command(i, slots[i].servo->control(settled.reading(i), t, period_s));
  }
  // Samplers read every servo and the plant between periods, before the next step starts.
  if (wants(kPhysicsEvents)) {
    const PhysicsEvent e{t};
    notify(kPhysicsEvents, [&](BusObserver* o) { o->on_physics(e); });
  }
  plant->step();
  ++counters.physics_ticks;
  next_physics += ticks(plant->period_us());
}

void Bus::Impl::advance_to(TimeUs now_us_target) {
  const Ticks target = ticks(now_us_target);
  for (;;) {
    const Next n = next_event();
    if (n.ev == Ev::None || n.at > target) break;
    now = std::max(now, n.at);
    switch (n.ev) {
      case Ev::Expiry:
        remove_fault(std::string(faults[n.index].active.id), FaultChange::Expired);
        break;
      case Ev::HostByte: {
        const HostByte hb = host_rx.front();
        host_rx.pop_front();
        arrive(hb);
        break;
      }
      case Ev::Tick:
        slots[n.index].last_tick_us = now_us();
        slots[n.index].servo->tick(now_us());
        servo_changed(n.index);
        break;
      case Ev::Physics:
        run_physics();
        break;
      case Ev::Noise:
        emit_noise(faults[n.index]);
        break;
      case Ev::TxByte:
        finish_byte(n.index);
        break;
      case Ev::None:
        break;
    }
  }
  now = std::max(now, target);
  flush();
}

TimeUs Bus::Impl::next_event_us() const {
  const Next n = next_event();
  return n.ev == Ev::None ? kNever : us(n.at);
}

}  // namespace lss::bus
