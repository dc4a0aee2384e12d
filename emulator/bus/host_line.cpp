// The host → servos line: host bytes paced at their baud, one parser per baud
// servos listen at, group-line bookkeeping, and delivering frames to servos
// (through the silent and duplicate_id faults).
#include "emulator/bus/bus_impl.hpp"

#include "protocol/frame.hpp"

namespace lss::bus {

using namespace detail;

void Bus::Impl::host_write(std::span<const std::uint8_t> bytes, std::uint32_t baud) {
  // Every byte queues behind those in flight, however many: the endpoints stop
  // reading past a bound (io::HostLineGate), so the host's write() blocks as on
  // a UART instead of bytes being lost here.
  if (baud == 0) {
    // A tty at 0 baud (B0: hang up) sends no character: garbage to every parser.
    counters.bytes_in += bytes.size();
    counters.garbage_bytes += bytes.size();
    for (auto& [b, parser] : parsers) parser.reset();
    return;
  }
  for (std::uint8_t b : bytes) {
    const Ticks start = std::max(now, host_line_free);
    const Ticks at = start + wire_ticks(1, baud);
    host_line_free = at;
    host_rx.push_back({at, b, baud});
  }
}

void Bus::Impl::arrive(const HostByte& hb) {
  ++counters.bytes_in;
  host_baud = hb.baud;
  notify(kByteEvents, [&](BusObserver* o) {
    o->on_bytes(Direction::HostToServos, std::span(&hb.byte, 1), us(hb.at));
  });
  // Servos listening at another baud sample garbage: their parsers lose sync.
  for (auto& [baud, parser] : parsers)
    if (baud != hb.baud) parser.reset();
  auto& parser = parsers[hb.baud];
  const auto garbage_before = parser.stats().garbage_bytes;
  auto frame = parser.push(hb.byte);
  const std::uint64_t garbage = parser.stats().garbage_bytes - garbage_before;
  counters.garbage_bytes += garbage;
  const bool line_end = hb.byte == '\r' || hb.byte == '\n';
  if (wants(kFrameEvents | kGarbageEvents)) track_raw(hb, garbage, frame.has_value());
  if (frame) {
    if (line_open) {
      line_earlier_frames_end = std::max(line_earlier_frames_end, line_this_frame_end);
    } else {
      line_earlier_frames_end = 0;
    }
    line_this_frame_end = 0;
    deliver(*frame, hb.baud);
    if (!line_end && wants(kFrameEvents)) host_raw += static_cast<char>(hb.byte);
    line_open = !line_end;
  } else if (line_end) {
    line_open = false;
  }
  if (line_end) end_slot_line();  // broadcast_slots.cpp: held slot answers go out
}

void Bus::Impl::deliver(const protocol::Frame& frame, std::uint32_t baud) {
  ++counters.frames_in;
  const TimeUs t = now_us();
  if (wants(kFrameEvents)) announce_frame(frame, baud, t);
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (listeners_dirty) {  // (also if a servo's frame made someone change the servos)
      for (std::size_t k = 0; k < slots.size(); ++k) refresh_listener(k);
      listeners_dirty = false;
    }
    const Listener& l = listeners[i];
    if (!l.powered) continue;
    if (l.baud != baud) {
      if (l.addressed_by(frame.id)) ++counters.frames_unheard;
      continue;
    }
    Slot& s = slots[i];
    bool deaf = false;
    std::optional<std::uint8_t> alias;
    bool has_duplicate = false;
    for (auto& f : faults) {
      if (!targets(f, i)) continue;
      if (f.active.spec.kind == FaultKind::Silent && !deaf && rng.chance(f.active.spec.probability)) deaf = true;
      if (f.active.spec.kind == FaultKind::DuplicateId && !has_duplicate) {
        has_duplicate = true;
        if (rng.chance(f.active.spec.probability)) alias = f.active.spec.as_id;
      }
    }
    if (has_duplicate) set_alias(i, alias);
    if (!listeners[i].addressed_by(frame.id)) continue;  // not for it: Servo::on_frame would do nothing
    if (deaf) {
      ++counters.frames_unheard;
      continue;
    }
    delivering = true;
    frame_delivered = &frame;
    s.servo->on_frame(frame, t, s.reply_fn);
    servo_changed(i);
    frame_delivered = nullptr;
    delivering = false;
  }
}

}  // namespace lss::bus
