// The inside of Bus (private to emulator/bus/): its state and the wire model's
// helpers. The member functions live by concern in bus.cpp (construction and
// the public API), host_line.cpp (host → servos: pacing, parsers, delivery),
// wire.cpp (servos → host: transmissions, collisions, output), fault_effects.cpp
// (applying faults), power.cpp (power and environment), scheduler.cpp (the
// event loop) and observers.cpp (announcing events to observers). Inside, time
// is kept in ticks (see Ticks below); the API speaks virtual microseconds.
// Nothing here reads a clock.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/servo/servo.hpp"
#include "protocol/parser.hpp"

namespace lss::bus::detail {

/// The bus's internal clock. One tick is one nanosecond of *wire* time: every
/// wire duration (byte times, reply latency, QID delay) is computed in real
/// nanoseconds whatever the timing, so byte times at 921600 do not drift and
/// fast timing has exactly real timing's orderings and overlaps. A virtual
/// microsecond is 1000 ticks under real timing and 1000 × kFastTimingFactor
/// under fast timing: there, the wire runs kFastTimingFactor times faster than
/// everything timed in virtual microseconds (boot, motion, physics, faults).
using Ticks = std::int64_t;
inline constexpr Ticks kNeverTicks = std::numeric_limits<Ticks>::max();

/// Ticks per microsecond of wire time, and per second.
inline constexpr Ticks kTicksPerWireUs = 1000;
inline constexpr Ticks kTicksPerWireSecond = 1'000'000'000;

/// Bits on the wire per byte: start bit, 8 data bits, stop bit (8N1).
inline constexpr std::int64_t kBitsPerByte = 10;

/// Conversion between virtual microseconds (the API) and ticks.
struct TickScale {
  Ticks per_us = kTicksPerWireUs;  ///< ticks per virtual microsecond

  static TickScale of(Timing timing) {
    return {timing == Timing::Fast ? kTicksPerWireUs * kFastTimingFactor : kTicksPerWireUs};
  }
  /// Virtual µs to ticks (kNever, and anything too far to count, stays never).
  Ticks ticks(TimeUs us) const { return us >= kNever / per_us ? kNeverTicks : us * per_us; }
  /// Ticks to virtual µs, rounded up.
  TimeUs us_ceil(Ticks t) const {
    if (t == kNeverTicks) return kNever;
    if (t <= 0) return t / per_us;
    return (t + per_us - 1) / per_us;
  }
};

/// Wire time of n bytes at baud, rounded up to the tick (the same under both timings).
inline Ticks wire_ticks(std::size_t n, std::uint32_t baud) {
  if (baud == 0) return 0;
  const std::int64_t num = static_cast<std::int64_t>(n) * kBitsPerByte * kTicksPerWireSecond;
  return (num + baud - 1) / baud;
}

/// A seeded generator whose outputs are fully specified by the standard
/// (mt19937_64's sequence is; std::uniform_* distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  std::uint64_t next() { return gen_(); }
  /// Uniform in [0, 1).
  double uniform01() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  /// Uniform in [0, n) for n > 0 (the tiny modulo bias is irrelevant here).
  std::uint64_t below(std::uint64_t n) { return next() % n; }
  /// True with probability p (p == 1 draws nothing, so steady faults keep the sequence).
  bool chance(double p) {
    if (p >= 1.0) return true;
    if (p <= 0.0) return false;
    return uniform01() < p;
  }

 private:
  std::mt19937_64 gen_;
};

/// One transmission on the servo→host line: a reply or a noise byte.
struct Tx {
  std::uint64_t seq = 0;
  int source = 0;          ///< slot index, or a negative number per noise fault
  Ticks start = 0;         ///< first bit on the wire
  Ticks query_end = 0;     ///< a reply: the last byte of the query it answers (Bus::answered)
  std::uint32_t baud = 0;
  std::string bytes;
  std::vector<bool> absorbed;  ///< merged into an overlapping byte of another transmitter
  std::size_t next = 0;        ///< next byte to finish
  bool corrupted_counted = false;
  std::vector<std::uint64_t> collided_with;

  Ticks byte_start(std::size_t k) const { return start + wire_ticks(k, baud); }
  Ticks byte_end(std::size_t k) const { return start + wire_ticks(k + 1, baud); }
  Ticks next_end() const { return next < bytes.size() ? byte_end(next) : kNeverTicks; }
  Ticks end() const { return byte_end(bytes.size() - 1); }
};

/// Two byte intervals share the wire.
inline bool overlaps(Ticks s1, Ticks e1, Ticks s2, Ticks e2) { return std::max(s1, s2) < std::min(e1, e2); }

/// One host byte in flight, and when its stop bit ends.
struct HostByte {
  Ticks at;
  std::uint8_t byte;
  std::uint32_t baud;
};

}  // namespace lss::bus::detail

namespace lss::bus {

struct Bus::Impl {
  using Ticks = detail::Ticks;
  using Tx = detail::Tx;
  using HostByte = detail::HostByte;

  struct Slot {
    /// Held in the slot (always engaged once the bus is built), not behind a
    /// pointer of its own: the control loop reaches all 251 in order each period.
    std::optional<servo::Servo> servo;
    bool powered = false;
    servo::ReplyFn reply_fn;
    Ticks tx_free = 0;              ///< when this servo's own transmitter is free
    TimeUs last_tick_us = -1;    ///< guards against a deadline that does not move
    double direct_torque_mnm = 0.0;
  };
  struct FaultRec {
    ActiveFault active;
    std::vector<std::size_t> slots;  ///< resolved targets
    std::uint64_t number = 0;        ///< the n of "fn"
    Ticks next_noise = detail::kNeverTicks;
  };

  BusConfig config;
  std::unique_ptr<physics::Plant> plant;
  servo::EepromStore& store;
  BusCounters counters;
  Environment env;
  detail::TickScale scale;  ///< virtual µs ↔ ticks (see Ticks)
  detail::Rng rng;
  std::vector<Slot> slots;
  /// The earliest servo timer (servo_deadline over all slots) and its slot,
  /// kept between events: a servo's timer changes only when the bus calls
  /// into it (frame, tick, power, stored mode, outside access), and each of
  /// those calls servos_changed(). Saves a scan of every servo per event.
  mutable bool servo_deadlines_dirty = true;
  mutable detail::Ticks earliest_servo_deadline = detail::kNeverTicks;
  mutable std::size_t earliest_servo_slot = 0;
  void servos_changed() { servo_deadlines_dirty = listeners_dirty = true; }
  /// Only slot i's servo may have changed its timer (or what it listens to):
  /// the earliest is kept without a scan unless i held it and its timer moved later.
  void servo_changed(std::size_t i);
  /// What deliver() asks of every servo for every frame, in one small array so
  /// that a frame does not visit 251 servos: whether its slot is powered, the
  /// baud it listens at and the IDs it answers to. Kept as the servo timers
  /// are: servo_changed(i) refreshes slot i, servos_changed() all of them
  /// (before the next frame). The alias is the bus's own (set_alias).
  struct Listener {
    std::uint32_t baud = 0;                ///< Servo::session_baud()
    std::optional<std::uint8_t> alias;     ///< the duplicate_id fault's extra ID
    std::uint8_t id = 0;                   ///< Servo::session_id()
    bool powered = false;
    /// As Servo::addressed_by.
    bool addressed_by(std::uint8_t frame_id) const { return servo::frame_addresses(frame_id, id, alias); }
  };
  std::vector<Listener> listeners;
  bool listeners_dirty = true;
  void refresh_listener(std::size_t i);
  /// Sets the extra ID slot i's servo answers to (the duplicate_id fault).
  void set_alias(std::size_t i, std::optional<std::uint8_t> alias);
  struct ObserverEntry {
    BusObserver* observer;  ///< null: removed while notifying (erased after)
    EventMask events;
  };
  std::vector<ObserverEntry> observers;
  EventMask wanted = 0;  ///< union of what the observers want: events nobody wants are not built
  int notifying = 0;
  bool servos_hooked = false;  ///< the servos' event hooks are installed (hook_servos)
  OutputSink sink;

  Ticks now = 0;
  Ticks built_at = 0;  ///< virtual time of construction, when every servo was powered on
  // host → servos
  std::deque<HostByte> host_rx;
  Ticks host_line_free = 0;
  std::uint32_t host_baud;
  std::map<std::uint32_t, protocol::Parser> parsers;
  // Group lines (`#0QD#5QD#10QD\r`): replies to a later frame of the same
  // line start after the replies to the earlier frames (see deliver()).
  bool line_open = false;          ///< the last frame was ended by '#', not a line end
  Ticks line_earlier_frames_end = 0;  ///< end of the replies to earlier frames of this line
  Ticks line_this_frame_end = 0;      ///< end of the replies to the frame being delivered
  bool delivering = false;
  // servos → host
  std::vector<Tx> line;
  std::uint64_t next_tx_seq = 1;
  std::vector<std::uint8_t> out_run;
  TimeUs out_run_us = 0;
  // observers only (kept while one wants them)
  std::string host_raw;                ///< host bytes of the frame being parsed, as written
  std::uint64_t garbage_run = 0;       ///< discarded host bytes not yet announced
  TimeUs garbage_run_us = 0;
  const protocol::Frame* frame_delivered = nullptr;  ///< the frame whose replies are being queued
  std::vector<AppliedFault> applied;   ///< faults that acted on the reply being queued
  // broadcast slots (broadcast_slots.cpp): replies to a broadcast query line
  // held per servo until the line ends, then laid out in slot order
  struct HeldReply {
    std::string text;          ///< as the servo meant it
    std::string_view letters;  ///< the reply's letters (the command table's, static)
    Ticks query_end = 0;       ///< the last byte of the query it answers
  };
  std::vector<std::vector<HeldReply>> slot_held;  ///< per servo (bus slot index)
  std::vector<std::string_view> slot_line_queries;  ///< the line's held queries' letters, in order
  std::uint64_t slot_line_frame = 0;  ///< counters.frames_in of the last frame in slot_line_queries
  std::int32_t slot_line_count = 0;   ///< largest SLOTCOUNT among the servos holding replies
  std::uint32_t slot_line_baud = 0;   ///< the baud the line was heard at
  Ticks slot_answers_end = 0;         ///< the last byte of the slot answers laid out so far
  // physics
  Ticks next_physics = 0;
  // faults
  std::vector<FaultRec> faults;
  std::uint64_t next_fault_number = 1;

  // ---- bus.cpp: construction ----
  Impl(BusConfig cfg, std::unique_ptr<physics::Plant> p, servo::EepromStore& s, TimeUs now_us);
  /// Throws std::invalid_argument naming the field of a bad configuration.
  void validate();

  Ticks ticks(TimeUs us) const { return scale.ticks(us); }
  TimeUs us(Ticks t) const { return scale.us_ceil(t); }
  TimeUs now_us() const { return us(now); }
  bool any_powered() const {
    for (const Slot& s : slots)
      if (s.powered) return true;
    return false;
  }

  // ---- observers.cpp ----
  bool wants(EventMask kinds) const { return (wanted & kinds) != 0; }
  /// Calls `f` on every observer that wants `kind`. Observers may add or
  /// remove observers from inside (removed ones are skipped, erased after).
  template <class F>
  void notify(EventMask kind, F&& f) {
    ++notifying;
    for (std::size_t k = 0; k < observers.size(); ++k)
      if (observers[k].observer && (observers[k].events & kind)) f(observers[k].observer);
    if (--notifying == 0) std::erase_if(observers, [](const ObserverEntry& e) { return !e.observer; });
  }
  void add_observer(BusObserver* o);
  void remove_observer(BusObserver* o);
  /// Keeps the host bytes of the frame being parsed (its `raw`) and announces
  /// runs of discarded bytes when they end. `garbage`: bytes this byte discarded.
  void track_raw(const HostByte& hb, std::uint64_t garbage, bool frame_done);
  void announce_frame(const protocol::Frame& frame, std::uint32_t baud, TimeUs t);
  /// A reply queued (start on the wire known) or dropped (start kNeverTicks).
  void announce_reply(std::size_t i, std::string_view meant, std::string_view wire, Ticks start,
                      std::string_view letters, Ticks query_end, int broadcast_slot);
  void announce_collision(const Tx& a, const Tx& b, Ticks at);
  void announce_power(std::size_t i, bool on);
  void announce_fault(const ActiveFault& f, FaultChange change);
  /// Installs the servos' event hooks (boots, safe mode) while an observer wants them, removes them when not.
  void hook_servos();

  // ---- power.cpp ----
  void set_power(std::size_t i, bool on);

  // ---- host_line.cpp: host → servos ----
  /// Queues host bytes behind those in flight, one byte time each.
  void host_write(std::span<const std::uint8_t> bytes, std::uint32_t baud);
  /// A host byte's stop bit ends: feed the parsers, deliver a frame.
  void arrive(const HostByte& hb);
  /// A frame reaches every powered servo listening at `baud` (after faults).
  void deliver(const protocol::Frame& frame, std::uint32_t baud);

  // ---- broadcast_slots.cpp ----
  /// Holds servo i's reply to a broadcast query while its slots are on (true:
  /// held, or dropped beyond the bound); false: not a slot answer.
  bool hold_for_slot(std::size_t i, std::string_view text, std::string_view letters);
  /// The host line ended: the held replies go on the line in slot order.
  void end_slot_line();

  // ---- wire.cpp: servos → host ----
  /// A servo's reply, ready at ready_us: held for its broadcast slot, or transmitted.
  void enqueue_reply(std::size_t i, const protocol::Reply& reply, TimeUs ready_us);
  /// Faults, then a transmission on the line no earlier than `ready`; false when
  /// a fault dropped it. broadcast_slot: the slot it answers in (-1 none).
  bool transmit(std::size_t i, std::string_view meant, std::string_view letters, Ticks ready, Ticks query_end,
                int broadcast_slot);
  /// When a reply the servo timed ready_us (now_us() + a firmware delay) may start.
  Ticks reply_ready(TimeUs ready_us) const;
  /// Flips `n` distinct bits of `text` (all of them if it has fewer).
  void flip_bits(std::string& text, std::int32_t n);
  /// The byte `next` of line[idx] finishes now: resolve overlaps and emit it.
  void finish_byte(std::size_t idx);
  void note_collision(Tx& a, Tx& b, Ticks at);
  void emit(std::uint8_t byte, TimeUs at_us);
  /// Tells observers about an input from outside, at the bus's time now.
  void announce(const BusInput& input) {
    if (!wants(kInputEvents)) return;
    const TimeUs t = now_us();
    notify(kInputEvents, [&](BusObserver* o) { o->on_input(input, t); });
  }

  /// Hands the bytes finished at the same microsecond to observers and the sink.
  void flush();

  // ---- fault_effects.cpp ----
  static bool targets(const FaultRec& f, std::size_t slot);
  std::vector<std::size_t> slots_of_id(std::uint8_t id) const;
  ActiveFault add_fault(const FaultSpec& spec);
  bool remove_fault(std::string_view id, FaultChange change = FaultChange::Removed);
  /// Recomputes the steady effects (physics and encoder) of every fault on these slots.
  void reapply(const std::vector<std::size_t>& affected);
  void emit_noise(FaultRec& f);

  // ---- scheduler.cpp ----
  enum class Ev { None, Expiry, HostByte, Tick, Physics, Noise, TxByte };
  struct Next {
    Ticks at = detail::kNeverTicks;
    Ev ev = Ev::None;
    std::size_t index = 0;
  };
  /// Keeps the earliest of n and (at, ev, index); ties go to the earlier Ev, then the lower index.
  static void consider(Next& n, Ticks at, Ev ev, std::size_t index);
  Ticks servo_deadline(std::size_t i) const;
  /// The earliest servo timer (recomputed after servos_changed()).
  Ticks earliest_servo() const;
  /// Calls fn(at, ev, index) for every pending deadline: the one list of what
  /// can happen next, read by next_event and next_output.
  template <class Fn>
  void each_deadline(Fn&& fn) const;
  Next next_event() const;
  /// Earliest time a byte may leave for the host without new input (see Bus::next_output_us).
  Ticks next_output() const;
  void run_physics();
  void advance_to(TimeUs now_us_target);
  TimeUs next_event_us() const;
  TimeUs next_output_us() const;
  TimeUs output_run_end_us(TimeUs from_us, TimeUs within_us) const;
};

}  // namespace lss::bus
