// Broadcast slots (DESIGN.md "Newer firmware", docs/protocol-notes.md
// "Broadcast slots"): while a servo's SLOTCOUNT is on, its replies to
// broadcast queries are held until the host's line ends; then every servo
// holding replies answers in its SLOT's turn, slot k starting when slot k-1's
// last byte has left plus the reply latency. A slot nobody answers is passed
// over after the time nominal replies would have taken; a line's slot 0 waits
// for an earlier line's slot answers to end. Everything is counted
// in wire ticks, so fast timing gives the same bytes as real timing.
#include "emulator/bus/bus_impl.hpp"

#include "protocol/frame.hpp"

namespace lss::bus {

using namespace detail;

namespace {

/// At most this many replies held per servo and line (a host line of queries
/// is unbounded; a real servo's buffer is not). Later ones are never sent.
constexpr std::size_t kMaxHeldReplies = 32;

/// The nominal reply a silent slot's time is counted in, per query of the
/// line: `*`, an ID of this many digits, the letters, a value of this many
/// characters, `\r` (e.g. `*11QD-450\r`: an assumption, the firmware's own
/// timeout is not public).
constexpr std::size_t kNominalIdDigits = 2;
constexpr std::size_t kNominalValueChars = 4;

}  // namespace

bool Bus::Impl::hold_for_slot(std::size_t i, std::string_view text, std::string_view letters) {
  if (!delivering || frame_delivered == nullptr || frame_delivered->id != protocol::kBroadcastId ||
      frame_delivered->spec->kind != protocol::Kind::Query)
    return false;
  const servo::BroadcastSlots b = slots[i].servo->broadcast_slots();
  if (!b.on()) return false;
  if (slot_held.size() != slots.size()) slot_held.resize(slots.size());
  if (slot_line_queries.empty() || slot_line_frame != counters.frames_in) {
    if (slot_line_queries.empty()) slot_line_baud = host_baud;
    slot_line_frame = counters.frames_in;
    if (slot_line_queries.size() < kMaxHeldReplies) slot_line_queries.push_back(letters);
  }
  slot_line_count = std::max(slot_line_count, b.count);
  auto& held = slot_held[i];
  if (held.size() < kMaxHeldReplies) held.push_back({std::string(text), letters, now});
  return true;
}

void Bus::Impl::end_slot_line() {
  if (slot_line_queries.empty()) return;
  const Ticks latency = config.reply_latency_us * kTicksPerWireUs;
  std::size_t nominal_bytes = 0;
  for (std::string_view l : slot_line_queries) nominal_bytes += 1 + kNominalIdDigits + l.size() + kNominalValueChars + 1;
  const Ticks silent = wire_ticks(nominal_bytes, slot_line_baud);
  // Slot 0: the latency after the line's last byte, or after the last byte of
  // an earlier line's slot answers still on the wire (the servos hear the wire
  // busy), whichever is later.
  Ticks start = std::max(reply_ready(now_us() + config.reply_latency_us), slot_answers_end + latency);
  for (std::int32_t k = 0; k < slot_line_count; ++k) {
    Ticks end = start;
    bool sent = false;
    for (std::size_t i = 0; i < slot_held.size(); ++i) {
      if (slot_held[i].empty() || !slots[i].powered) continue;
      const servo::BroadcastSlots b = slots[i].servo->broadcast_slots();
      if (!b.answers() || b.slot != k) continue;  // no slot (silent), or another one
      for (const HeldReply& r : slot_held[i]) sent |= transmit(i, r.text, r.letters, start, r.query_end, k);
      end = std::max(end, slots[i].tx_free);  // two servos in one slot: both transmit, they collide
    }
    if (sent) slot_answers_end = std::max(slot_answers_end, end);
    start = (sent ? end : start + silent) + latency;
  }
  for (auto& held : slot_held) held.clear();
  slot_line_queries.clear();
  slot_line_count = 0;
}

}  // namespace lss::bus
