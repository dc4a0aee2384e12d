// The servos → host line: replies become transmissions (after reply faults),
// overlapping transmissions collide byte by byte, finished bytes go to the
// observers and the output sink.
#include "emulator/bus/bus_impl.hpp"

#include "protocol/frame.hpp"
#include "protocol/reply.hpp"

namespace lss::bus {

using namespace detail;

namespace {

/// The first byte of `u` that ends after `at`: the bytes before it end at or
/// before `at`, so none of them overlaps a byte starting at `at`.
std::size_t first_byte_ending_after(const Tx& u, Ticks at) {
  const Ticks d = at - u.start;
  if (d < 0 || u.bytes.empty()) return 0;
  if (d >= u.end() - u.start) return u.bytes.size();
  // byte_end(j) <= at  <=>  ceil((j + 1) * bits * 1e9 / baud) <= d  <=>  (j + 1) * bits * 1e9 <= d * baud
  // (d is less than the transmission's length here, so d * baud is small).
  return static_cast<std::size_t>(d * static_cast<Ticks>(u.baud) / (kBitsPerByte * kTicksPerWireSecond));
}

}  // namespace

Bus::Impl::Ticks Bus::Impl::reply_ready(TimeUs ready_us) const {
  // The servo times a reply from the microsecond it was handed the frame
  // (now_us()); the difference is firmware time, a wire duration: it is counted
  // at wire scale from now rounded up to a wire microsecond, which under real
  // timing is exactly ticks(ready_us).
  const Ticks base = (now + kTicksPerWireUs - 1) / kTicksPerWireUs * kTicksPerWireUs;
  return std::max(now, base + (ready_us - now_us()) * kTicksPerWireUs);
}

void Bus::Impl::enqueue_reply(std::size_t i, const protocol::Reply& reply, TimeUs ready_us) {
  if (!slots[i].powered || reply.size == 0) return;
  const std::string_view letters = frame_delivered ? frame_delivered->spec->reply : std::string_view{};
  if (hold_for_slot(i, reply.view(), letters)) return;
  transmit(i, reply.view(), letters, reply_ready(ready_us), now, -1);
}

bool Bus::Impl::transmit(std::size_t i, std::string_view meant, std::string_view letters, Ticks ready,
                         Ticks query_end, int broadcast_slot) {
  Slot& s = slots[i];
  std::string text(meant);
  const bool observed = wants(kReplyEvents);
  if (observed) applied.clear();
  // What the faults did; counted only once the reply is known to go out, so a
  // reply a later fault drops counts as dropped and nothing else.
  bool delayed = false, truncated = false, corrupted = false;
  for (auto& f : faults) {
    if (!targets(f, i)) continue;
    const auto& spec = f.active.spec;
    bool acted = false;
    switch (spec.kind) {
      case FaultKind::DropReply:
        if (rng.chance(spec.probability)) {
          ++counters.replies_dropped;
          if (observed) {
            applied.push_back({f.active.id, spec.kind});
            announce_reply(i, meant, {}, kNeverTicks, letters, query_end, broadcast_slot);
          }
          return false;
        }
        break;
      case FaultKind::DelayReply:
        if (rng.chance(spec.probability)) {
          ready += ticks(static_cast<TimeUs>(spec.delay_ms) * 1000);  // virtual time, not wire time
          delayed = acted = true;
        }
        break;
      case FaultKind::TruncateReply:
        if (text.size() > 1 && rng.chance(spec.probability)) {
          text.resize(1 + rng.below(text.size() - 1));
          truncated = acted = true;
        }
        break;
      case FaultKind::CorruptReply:
        if (rng.chance(spec.probability)) {
          flip_bits(text, spec.bit_flips);
          corrupted = acted = true;
        }
        break;
      default:
        break;
    }
    if (acted && observed) applied.push_back({f.active.id, spec.kind});
  }
  counters.replies_delayed += delayed;
  counters.replies_truncated += truncated;
  counters.replies_corrupted += corrupted;  // once per reply, however many faults flipped its bits
  Tx tx;
  tx.seq = next_tx_seq++;
  tx.source = static_cast<int>(i);
  tx.query_end = query_end;
  tx.start = std::max(ready, s.tx_free);
  // A reply to a later frame of a group line waits for the replies to the
  // earlier frames: each query of the line is answered in order, as
  // firmware 370 promises. Servos answering the same frame still collide.
  if (delivering) tx.start = std::max(tx.start, line_earlier_frames_end);
  tx.baud = s.servo->session_baud();
  tx.bytes = std::move(text);
  // tx.absorbed stays empty until one of its bytes is absorbed (finish_byte).
  tx.corrupted_counted = corrupted;  // a collision later does not count it a second time
  s.tx_free = tx.start + wire_ticks(tx.bytes.size(), tx.baud);
  if (delivering) line_this_frame_end = std::max(line_this_frame_end, s.tx_free);
  ++counters.replies_out;
  if (observed) announce_reply(i, meant, tx.bytes, tx.start, letters, query_end, broadcast_slot);
  line.push_back(std::move(tx));
  return true;
}

void Bus::Impl::flip_bits(std::string& text, std::int32_t n) {
  const std::size_t bits = text.size() * 8;
  std::vector<std::size_t> chosen;
  for (std::int32_t k = 0; k < n && chosen.size() < bits; ++k) {
    std::size_t bit;
    do bit = rng.below(bits);
    while (std::find(chosen.begin(), chosen.end(), bit) != chosen.end());
    chosen.push_back(bit);
    text[bit / 8] = static_cast<char>(static_cast<std::uint8_t>(text[bit / 8]) ^ (1u << (bit % 8)));
  }
}

void Bus::Impl::finish_byte(std::size_t idx) {
  Tx& t = line[idx];
  const std::size_t k = t.next++;
  // `absorbed` is empty until a byte is absorbed: most transmissions (every
  // noise byte that collides with nothing) never allocate it.
  if (k >= t.absorbed.size() || !t.absorbed[k]) {
    std::uint8_t value = static_cast<std::uint8_t>(t.bytes[k]);
    const Ticks s = t.byte_start(k), e = t.byte_end(k);
    for (Tx& u : line) {
      if (u.seq == t.seq || u.source == t.source) continue;
      for (std::size_t j = first_byte_ending_after(u, s); j < u.bytes.size(); ++j) {
        const Ticks us = u.byte_start(j), ue = u.byte_end(j);
        if (us > e) break;
        if (!overlaps(s, e, us, ue)) continue;
        // Collision rule: the receiver sees the wired-AND of both bytes
        // (a driven 0 wins on an idle-high UART line), further garbled by a
        // seeded non-zero mask for the framing errors overlapping start
        // bits cause. The earlier-finishing byte carries the result; the
        // other is absorbed into it.
        const auto mask = static_cast<std::uint8_t>(1 + rng.below(255));
        value = static_cast<std::uint8_t>((value & static_cast<std::uint8_t>(u.bytes[j])) ^ mask);
        if (j >= u.next) {
          if (u.absorbed.empty()) u.absorbed.assign(u.bytes.size(), false);
          u.absorbed[j] = true;
        }
        note_collision(t, u, e);
      }
    }
    emit(value, us(e));
  }
  if (t.next >= t.bytes.size()) line.erase(line.begin() + static_cast<std::ptrdiff_t>(idx));
}

void Bus::Impl::note_collision(Tx& a, Tx& b, Ticks at) {
  if (std::find(a.collided_with.begin(), a.collided_with.end(), b.seq) != a.collided_with.end()) return;
  a.collided_with.push_back(b.seq);
  b.collided_with.push_back(a.seq);
  ++counters.collisions;
  for (Tx* x : {&a, &b}) {
    if (x->source >= 0 && !x->corrupted_counted) {
      x->corrupted_counted = true;
      ++counters.replies_corrupted;
    }
  }
  announce_collision(a, b, at);
}

void Bus::Impl::emit(std::uint8_t byte, TimeUs at_us) {
  if (!out_run.empty() && at_us != out_run_us) flush();
  out_run_us = at_us;
  out_run.push_back(byte);
  ++counters.bytes_out;
}

void Bus::Impl::flush() {
  if (out_run.empty()) return;
  notify(kByteEvents, [&](BusObserver* o) { o->on_bytes(Direction::ServosToHost, out_run, out_run_us); });
  if (sink) sink(out_run, out_run_us);
  out_run.clear();
}

}  // namespace lss::bus
