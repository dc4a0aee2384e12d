// Announcing what happens on the bus to its observers (events.hpp): each
// event is built only when a registered observer wants its kind.
#include "emulator/bus/bus_impl.hpp"

#include "protocol/frame.hpp"

namespace lss::bus {

using namespace detail;

void Bus::Impl::add_observer(BusObserver* o) {
  for (const auto& e : observers)
    if (e.observer == o) return;
  observers.push_back({o, o->events()});
  wanted |= o->events();
  hook_servos();
  // The power-ons of construction happened before anyone could observe them: an
  // observer that joins while the bus is still at that time hears them now.
  if ((o->events() & kPowerEvents) != 0 && now == built_at) {
    for (std::size_t i = 0; i < slots.size(); ++i) {
      if (!slots[i].powered) continue;
      const PowerEvent e{i, slots[i].servo->session_id(), true, now_us()};
      o->on_power(e);
    }
  }
}

void Bus::Impl::remove_observer(BusObserver* o) {
  wanted = 0;
  for (auto& e : observers) {
    if (e.observer == o) e.observer = nullptr;
    if (e.observer) wanted |= e.events;
  }
  if (notifying == 0) std::erase_if(observers, [](const ObserverEntry& e) { return !e.observer; });
  hook_servos();
}

void Bus::Impl::track_raw(const HostByte& hb, std::uint64_t garbage, bool frame_done) {
  const char c = static_cast<char>(hb.byte);
  // The byte that completes a frame belongs to it when it ends a line, else
  // it starts the next command ('#', or the letter of a group line's next
  // query): arrive() adds it after the frame is announced.
  const bool line_end = c == '\r' || c == '\n';
  if (!frame_done || line_end) host_raw += c;
  if (garbage > 0) {
    host_raw.erase(0, std::min<std::size_t>(host_raw.size(), garbage));
    garbage_run += garbage;
    garbage_run_us = us(hb.at);
  }
  // Bounded: the parser discards longer frames anyway.
  if (host_raw.size() > 2 * protocol::Parser::kMaxFrameLength)
    host_raw.erase(0, host_raw.size() - protocol::Parser::kMaxFrameLength);
  // A run ends at a byte that is not discarded, or when the host line falls idle.
  if (garbage_run > 0 && (garbage == 0 || host_rx.empty())) {
    const GarbageEvent e{garbage_run, garbage_run_us};
    garbage_run = 0;
    notify(kGarbageEvents, [&](BusObserver* o) { o->on_garbage(e); });
  }
}

void Bus::Impl::announce_frame(const protocol::Frame& frame, std::uint32_t baud, TimeUs t) {
  const FrameEvent e{frame, baud, t, host_raw};
  notify(kFrameEvents, [&](BusObserver* o) { o->on_frame(e); });
  host_raw.clear();
}

void Bus::Impl::announce_reply(std::size_t i, std::string_view meant, std::string_view wire, Ticks start,
                               std::string_view letters, Ticks query_end, int broadcast_slot) {
  ReplyEvent e;
  e.slot = i;
  e.id = slots[i].servo->session_id();
  e.cmd = letters;
  e.text = meant;
  e.wire = wire;
  e.start_us = us(start);
  e.query_end_us = us(query_end);
  e.broadcast_slot = broadcast_slot;
  e.faults = applied;
  e.dropped = start == kNeverTicks;
  notify(kReplyEvents, [&](BusObserver* o) { o->on_reply(e); });
}

void Bus::Impl::announce_collision(const Tx& a, const Tx& b, Ticks at) {
  if (!wants(kCollisionEvents)) return;
  const auto slot_of = [](const Tx& x) { return x.source >= 0 ? static_cast<std::size_t>(x.source) : SIZE_MAX; };
  const auto id_of = [this](const Tx& x) {
    return x.source >= 0 ? int{slots[static_cast<std::size_t>(x.source)].servo->session_id()} : -1;
  };
  const CollisionEvent e{slot_of(a), slot_of(b), id_of(a), id_of(b), us(at)};
  notify(kCollisionEvents, [&](BusObserver* o) { o->on_collision(e); });
}

void Bus::Impl::announce_power(std::size_t i, bool on) {
  if (!wants(kPowerEvents)) return;
  const PowerEvent e{i, slots[i].servo->session_id(), on, now_us()};
  notify(kPowerEvents, [&](BusObserver* o) { o->on_power(e); });
}

void Bus::Impl::announce_fault(const ActiveFault& f, FaultChange change) {
  if (!wants(kFaultEvents)) return;
  const FaultEvent e{f, change, now_us()};
  notify(kFaultEvents, [&](BusObserver* o) { o->on_fault(e); });
}

void Bus::Impl::hook_servos() {
  const bool want = wants(kBootEvents | kSafeModeEvents);
  if (want == servos_hooked) return;
  servos_hooked = want;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (!want) {
      slots[i].servo->set_event_hook({});
      continue;
    }
    slots[i].servo->set_event_hook([this, i](const servo::ServoEvent& se) {
      const servo::Servo& sv = *slots[i].servo;
      if (se.kind == servo::ServoEvent::Kind::BootEnded) {
        const BootEvent e{i, sv.session_id(), sv.power_state() == servo::PowerState::Rc, se.at_us};
        notify(kBootEvents, [&](BusObserver* o) { o->on_boot(e); });
      } else {
        const SafeModeEvent e{i, sv.session_id(), se.safe_reason, se.at_us};
        notify(kSafeModeEvents, [&](BusObserver* o) { o->on_safe_mode(e); });
      }
    });
  }
}

}  // namespace lss::bus
