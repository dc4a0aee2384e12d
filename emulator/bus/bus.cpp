// The shared wire of one bus (see bus.hpp and docs/protocol-notes.md "Wire and
// timing"): a scheduler of absolute deadlines in virtual time, kept in
// nanoseconds inside so byte times at high bauds do not drift; the API speaks
// microseconds. Nothing here reads a clock.
#include "emulator/bus/bus.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>

#include "emulator/servo/servo.hpp"
#include "protocol/bauds.hpp"
#include "protocol/frame.hpp"
#include "protocol/parser.hpp"
#include "protocol/reply.hpp"

namespace lss::bus {

namespace {

using Ns = std::int64_t;
constexpr Ns kNeverNs = std::numeric_limits<Ns>::max();

/// Bits on the wire per byte: start bit, 8 data bits, stop bit (8N1).
constexpr std::int64_t kBitsPerByte = 10;
constexpr std::int64_t kNsPerSecond = 1'000'000'000;

Ns to_ns(TimeUs us) {
  if (us >= kNever / 1000) return kNeverNs;
  return us * 1000;
}

TimeUs to_us_ceil(Ns ns) {
  if (ns == kNeverNs) return kNever;
  if (ns <= 0) return ns / 1000;
  return (ns + 999) / 1000;
}

/// Wire time of n bytes at baud (0 in Fast timing), rounded up to the ns.
Ns wire_ns(std::size_t n, std::uint32_t baud, bool fast) {
  if (fast || baud == 0) return 0;
  const std::int64_t num = static_cast<std::int64_t>(n) * kBitsPerByte * kNsPerSecond;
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
  Ns start = 0;            ///< first bit on the wire
  std::uint32_t baud = 0;
  bool fast = false;
  std::string bytes;
  std::vector<bool> absorbed;  ///< merged into an overlapping byte of another transmitter
  std::size_t next = 0;        ///< next byte to finish
  bool corrupted_counted = false;
  std::vector<std::uint64_t> collided_with;

  Ns byte_start(std::size_t k) const { return start + wire_ns(k, baud, fast); }
  Ns byte_end(std::size_t k) const { return start + wire_ns(k + 1, baud, fast); }
  Ns next_end() const { return next < bytes.size() ? byte_end(next) : kNeverNs; }
  Ns end() const { return byte_end(bytes.size() - 1); }
};

/// Two byte intervals share the wire: they overlap, or they start together
/// (so zero-length bytes of Fast timing collide when simultaneous).
bool overlaps(Ns s1, Ns e1, Ns s2, Ns e2) { return std::max(s1, s2) < std::min(e1, e2) || s1 == s2; }

struct HostByte {
  Ns at;
  std::uint8_t byte;
  std::uint32_t baud;
};

std::uint32_t fnv1a(std::string_view s) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : s) {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

}  // namespace

std::span<const std::uint32_t> supported_bauds() { return protocol::kSupportedBauds; }

bool is_supported_baud(std::uint32_t baud) { return protocol::is_supported_baud(baud); }

std::uint32_t derive_serial(std::string_view bus_name, std::size_t slot) {
  // 8 digits like real LSS labels: 1xxxx000 + slot; a bus has at most 255 slots.
  return 10'000'000u + (fnv1a(bus_name) % 89'990u) * 1000u + static_cast<std::uint32_t>(slot % 1000);
}

struct Bus::Impl {
  struct Slot {
    std::unique_ptr<servo::Servo> servo;
    servo::ReplyFn reply_fn;
    bool powered = false;
    Ns tx_free = 0;              ///< when this servo's own transmitter is free
    TimeUs last_tick_us = -1;    ///< guards against a deadline that does not move
    double direct_torque_mnm = 0.0;
  };
  struct FaultRec {
    ActiveFault active;
    std::vector<std::size_t> slots;  ///< resolved targets
    std::uint64_t number = 0;        ///< the n of "fn"
    Ns next_noise = kNeverNs;
  };

  BusConfig config;
  std::unique_ptr<physics::Plant> plant;
  servo::EepromStore& store;
  BusCounters counters;
  Environment env;
  Rng rng;
  std::vector<Slot> slots;
  std::vector<BusObserver*> observers;
  OutputSink sink;

  Ns now = 0;
  // host → servos
  std::deque<HostByte> host_rx;
  Ns host_line_free = 0;
  std::uint32_t host_baud;
  std::map<std::uint32_t, protocol::Parser> parsers;
  // Group lines (`#0QD#5QD#10QD\r`): replies to a later frame of the same
  // line start after the replies to the earlier frames (see deliver()).
  bool line_open = false;          ///< the last frame was ended by '#', not a line end
  Ns line_earlier_frames_end = 0;  ///< end of the replies to earlier frames of this line
  Ns line_this_frame_end = 0;      ///< end of the replies to the frame being delivered
  bool delivering = false;
  // servos → host
  std::vector<Tx> line;
  std::uint64_t next_tx_seq = 1;
  std::vector<std::uint8_t> out_run;
  TimeUs out_run_us = 0;
  // physics
  Ns next_physics = 0;
  // faults
  std::vector<FaultRec> faults;
  std::uint64_t next_fault_number = 1;

  Impl(BusConfig cfg, std::unique_ptr<physics::Plant> p, servo::EepromStore& s, TimeUs now_us)
      : config(std::move(cfg)), plant(std::move(p)), store(s), rng(config.seed), host_baud(config.baud) {
    validate();
    env.supply_mv = config.supply_mv;
    env.ambient_dc = config.ambient_dc;
    now = to_ns(std::max<TimeUs>(now_us, 0));
    plant->set_supply_mv(env.supply_mv);
    plant->set_ambient_dc(env.ambient_dc);
    const bool fast = config.timing == Timing::Fast;
    servo::ServoTiming timing{config.boot_delay_us, fast ? 0 : config.reply_latency_us};
    slots.resize(config.servos.size());
    for (std::size_t i = 0; i < slots.size(); ++i) {
      const auto& sc = config.servos[i];
      servo::ServoIdentity identity{sc.model, sc.serial != 0 ? sc.serial : derive_serial(config.name, i),
                                    sc.factory_id, config.baud};
      slots[i].servo = std::make_unique<servo::Servo>(identity, timing, store);
      slots[i].reply_fn = [this, i](const protocol::Reply& reply, TimeUs ready_us) {
        enqueue_reply(i, reply, ready_us);
      };
    }
    for (std::size_t i = 0; i < slots.size(); ++i) set_power(i, true);
  }

  void validate() {
    if (!plant) throw std::invalid_argument("plant: a bus needs a plant");
    if (!is_supported_baud(config.baud)) throw std::invalid_argument("baud: unsupported " + std::to_string(config.baud));
    if (plant->joint_count() != config.servos.size())
      throw std::invalid_argument("servos: the plant has " + std::to_string(plant->joint_count()) +
                                  " joints for " + std::to_string(config.servos.size()) + " servos");
    if (plant->period_us() <= 0) throw std::invalid_argument("plant: period must be positive");
    if (config.reply_latency_us < 0) throw std::invalid_argument("reply_latency_us: must not be negative");
    if (config.boot_delay_us < 0) throw std::invalid_argument("boot_delay_us: must not be negative");
    if (config.servos.size() > 255) throw std::invalid_argument("servos: at most 255 on one bus");
    std::vector<std::uint32_t> serials;
    for (std::size_t i = 0; i < config.servos.size(); ++i) {
      const auto& sc = config.servos[i];
      if (sc.factory_id > 250) throw std::invalid_argument("servos: factory ID " + std::to_string(sc.factory_id) + " (0..250)");
      serials.push_back(sc.serial != 0 ? sc.serial : derive_serial(config.name, i));
    }
    std::sort(serials.begin(), serials.end());
    if (std::adjacent_find(serials.begin(), serials.end()) != serials.end())
      throw std::invalid_argument("servos: two servos share a serial number");
  }

  bool fast() const { return config.timing == Timing::Fast; }
  TimeUs now_us() const { return to_us_ceil(now); }

  bool any_powered() const {
    return std::any_of(slots.begin(), slots.end(), [](const Slot& s) { return s.powered; });
  }

  // ---- power -------------------------------------------------------------

  void set_power(std::size_t i, bool on) {
    Slot& s = slots[i];
    if (on) {
      if (!any_powered()) {
        const Ns period = to_ns(plant->period_us());
        next_physics = ((now + period - 1) / period) * period;
      }
      s.powered = true;
      plant->set_powered(i, true);
      s.servo->power_on(now_us());
    } else {
      s.powered = false;
      s.servo->power_off(now_us());
      plant->set_powered(i, false);
      // A reply being sent is cut where it is; queued ones never start.
      std::erase_if(line, [&](const Tx& tx) { return tx.source == static_cast<int>(i); });
      s.tx_free = 0;
    }
  }

  // ---- host → servos -----------------------------------------------------

  void host_write(std::span<const std::uint8_t> bytes, std::uint32_t baud) {
    for (std::uint8_t b : bytes) {
      if (baud == 0 || host_rx.size() >= kMaxHostBacklog) {
        ++counters.host_bytes_overflowed;
        continue;
      }
      const Ns start = std::max(now, host_line_free);
      const Ns at = start + wire_ns(1, baud, fast());
      host_line_free = at;
      host_rx.push_back({at, b, baud});
    }
  }

  void arrive(const HostByte& hb) {
    ++counters.bytes_in;
    host_baud = hb.baud;
    for (auto* o : observers) o->on_bytes(Direction::HostToServos, std::span(&hb.byte, 1), to_us_ceil(hb.at));
    // Servos listening at another baud sample garbage: their parsers lose sync.
    for (auto& [baud, parser] : parsers)
      if (baud != hb.baud) parser.reset();
    auto& parser = parsers[hb.baud];
    const auto garbage_before = parser.stats().garbage_bytes;
    auto frame = parser.push(hb.byte);
    counters.garbage_bytes += parser.stats().garbage_bytes - garbage_before;
    const bool line_end = hb.byte == '\r' || hb.byte == '\n';
    if (frame) {
      if (line_open) {
        line_earlier_frames_end = std::max(line_earlier_frames_end, line_this_frame_end);
      } else {
        line_earlier_frames_end = 0;
      }
      line_this_frame_end = 0;
      deliver(*frame, hb.baud);
      line_open = !line_end;
    } else if (line_end) {
      line_open = false;
    }
  }

  void deliver(const protocol::Frame& frame, std::uint32_t baud) {
    ++counters.frames_in;
    const TimeUs t = now_us();
    for (auto* o : observers) o->on_frame(frame, baud, t);
    for (std::size_t i = 0; i < slots.size(); ++i) {
      Slot& s = slots[i];
      if (!s.powered) continue;
      if (s.servo->session_baud() != baud) {
        if (s.servo->addressed_by(frame.id)) ++counters.frames_unheard;
        continue;
      }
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
      if (has_duplicate) s.servo->set_alias_id(alias);
      if (deaf) {
        if (s.servo->addressed_by(frame.id)) ++counters.frames_unheard;
        continue;
      }
      delivering = true;
      s.servo->on_frame(frame, t, s.reply_fn);
      delivering = false;
    }
  }

  // ---- servos → host -----------------------------------------------------

  void enqueue_reply(std::size_t i, const protocol::Reply& reply, TimeUs ready_us) {
    Slot& s = slots[i];
    if (!s.powered || reply.size == 0) return;
    std::string text(reply.view());
    Ns ready = std::max(now, to_ns(ready_us));
    for (auto& f : faults) {
      if (!targets(f, i)) continue;
      const auto& spec = f.active.spec;
      switch (spec.kind) {
        case FaultKind::DropReply:
          if (rng.chance(spec.probability)) {
            ++counters.replies_dropped;
            return;
          }
          break;
        case FaultKind::DelayReply:
          if (rng.chance(spec.probability)) {
            ready += static_cast<Ns>(spec.delay_ms) * 1'000'000;
            ++counters.replies_delayed;
          }
          break;
        case FaultKind::TruncateReply:
          if (text.size() > 1 && rng.chance(spec.probability)) {
            text.resize(1 + rng.below(text.size() - 1));
            ++counters.replies_truncated;
          }
          break;
        case FaultKind::CorruptReply:
          if (rng.chance(spec.probability)) {
            flip_bits(text, spec.bit_flips);
            ++counters.replies_corrupted;
          }
          break;
        default:
          break;
      }
    }
    Tx tx;
    tx.seq = next_tx_seq++;
    tx.source = static_cast<int>(i);
    tx.start = std::max(ready, s.tx_free);
    // A reply to a later frame of a group line waits for the replies to the
    // earlier frames: each query of the line is answered in order, as
    // firmware 370 promises. Servos answering the same frame still collide.
    if (delivering) tx.start = std::max(tx.start, line_earlier_frames_end);
    tx.baud = s.servo->session_baud();
    tx.fast = fast();
    tx.bytes = std::move(text);
    tx.absorbed.assign(tx.bytes.size(), false);
    tx.corrupted_counted = false;
    s.tx_free = tx.start + wire_ns(tx.bytes.size(), tx.baud, tx.fast);
    if (delivering) line_this_frame_end = std::max(line_this_frame_end, s.tx_free);
    ++counters.replies_out;
    for (auto* o : observers) o->on_reply(i, reply.view(), to_us_ceil(tx.start));
    line.push_back(std::move(tx));
  }

  /// Flips `n` distinct bits of `text` (all of them if it has fewer).
  void flip_bits(std::string& text, std::int32_t n) {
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

  /// The byte `next` of line[idx] finishes now: resolve overlaps and emit it.
  void finish_byte(std::size_t idx) {
    Tx& t = line[idx];
    const std::size_t k = t.next++;
    if (!t.absorbed[k]) {
      std::uint8_t value = static_cast<std::uint8_t>(t.bytes[k]);
      const Ns s = t.byte_start(k), e = t.byte_end(k);
      for (Tx& u : line) {
        if (u.seq == t.seq || u.source == t.source) continue;
        for (std::size_t j = 0; j < u.bytes.size(); ++j) {
          const Ns us = u.byte_start(j), ue = u.byte_end(j);
          if (us > e) break;
          if (!overlaps(s, e, us, ue)) continue;
          // Collision rule: the receiver sees the wired-AND of both bytes
          // (a driven 0 wins on an idle-high UART line), further garbled by a
          // seeded non-zero mask for the framing errors overlapping start
          // bits cause. The earlier-finishing byte carries the result; the
          // other is absorbed into it.
          const auto mask = static_cast<std::uint8_t>(1 + rng.below(255));
          value = static_cast<std::uint8_t>((value & static_cast<std::uint8_t>(u.bytes[j])) ^ mask);
          if (j >= u.next) u.absorbed[j] = true;
          note_collision(t, u, e);
        }
      }
      emit(value, to_us_ceil(e));
    }
    if (t.next >= t.bytes.size()) line.erase(line.begin() + static_cast<std::ptrdiff_t>(idx));
  }

  void note_collision(Tx& a, Tx& b, Ns at) {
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
    const auto slot_of = [](const Tx& x) { return x.source >= 0 ? static_cast<std::size_t>(x.source) : SIZE_MAX; };
    for (auto* o : observers) o->on_collision(slot_of(a), slot_of(b), to_us_ceil(at));
  }

  void emit(std::uint8_t byte, TimeUs at_us) {
    if (!out_run.empty() && at_us != out_run_us) flush();
    out_run_us = at_us;
    out_run.push_back(byte);
    ++counters.bytes_out;
  }

  void flush() {
    if (out_run.empty()) return;
    for (auto* o : observers) o->on_bytes(Direction::ServosToHost, out_run, out_run_us);
    if (sink) sink(out_run, out_run_us);
    out_run.clear();
  }

  // ---- faults ------------------------------------------------------------

  static bool targets(const FaultRec& f, std::size_t slot) {
    return std::find(f.slots.begin(), f.slots.end(), slot) != f.slots.end();
  }

  std::vector<std::size_t> slots_of_id(std::uint8_t id) const {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      bool match = slots[i].servo->session_id() == id;
      for (const auto& f : faults)
        if (f.active.spec.kind == FaultKind::DuplicateId && f.active.spec.as_id == id && targets(f, i)) match = true;
      if (match) out.push_back(i);
    }
    return out;
  }

  ActiveFault add_fault(const FaultSpec& spec) {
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
    if (spec.kind == FaultKind::Noise) rec.next_noise = now + kNsPerSecond / spec.bytes_per_s;
    faults.push_back(rec);
    reapply(rec.slots);
    return rec.active;
  }

  bool remove_fault(std::string_view id) {
    auto it = std::find_if(faults.begin(), faults.end(), [&](const FaultRec& f) { return f.active.id == id; });
    if (it == faults.end()) return false;
    std::vector<std::size_t> affected = it->slots;
    const bool was_duplicate = it->active.spec.kind == FaultKind::DuplicateId;
    faults.erase(it);
    if (was_duplicate)
      for (std::size_t i : affected) slots[i].servo->set_alias_id(std::nullopt);
    reapply(affected);
    return true;
  }

  /// Recomputes the steady effects (physics and encoder) of every fault on these slots.
  void reapply(const std::vector<std::size_t>& affected) {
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

  void emit_noise(FaultRec& f) {
    const Ns interval = std::max<Ns>(1, kNsPerSecond / f.active.spec.bytes_per_s);
    f.next_noise += interval;
    if (!rng.chance(f.active.spec.probability)) return;
    Tx tx;
    tx.seq = next_tx_seq++;
    tx.source = -static_cast<int>(f.number);
    tx.start = now;
    tx.baud = host_baud;
    tx.fast = fast();
    tx.bytes.assign(1, static_cast<char>(rng.below(256)));
    tx.absorbed.assign(1, false);
    ++counters.noise_bytes;
    line.push_back(std::move(tx));
  }

  // ---- the scheduler -----------------------------------------------------

  enum class Ev { None, Expiry, HostByte, Tick, Physics, Noise, TxByte };

  struct Next {
    Ns at = kNeverNs;
    Ev ev = Ev::None;
    std::size_t index = 0;
  };

  static void consider(Next& n, Ns at, Ev ev, std::size_t index) {
    // Ties go to the earlier category (Ev order), then the lower index.
    if (at < n.at || (at == n.at && ev < n.ev)) n = {at, ev, index};
  }

  Ns servo_deadline(std::size_t i) const {
    const TimeUs d = slots[i].servo->next_deadline_us();
    if (d == kNever) return kNeverNs;
    return to_ns(std::max(d, slots[i].last_tick_us + 1));
  }

  Next next_event() const {
    Next n;
    for (std::size_t i = 0; i < faults.size(); ++i) {
      if (faults[i].active.expires_us) consider(n, to_ns(*faults[i].active.expires_us), Ev::Expiry, i);
      if (faults[i].next_noise != kNeverNs) consider(n, faults[i].next_noise, Ev::Noise, i);
    }
    if (!host_rx.empty()) consider(n, host_rx.front().at, Ev::HostByte, 0);
    for (std::size_t i = 0; i < slots.size(); ++i) consider(n, servo_deadline(i), Ev::Tick, i);
    if (any_powered()) consider(n, next_physics, Ev::Physics, 0);
    for (std::size_t i = 0; i < line.size(); ++i) consider(n, line[i].next_end(), Ev::TxByte, i);
    return n;
  }

  void run_physics() {
    const TimeUs t = now_us();
    const double period_s = static_cast<double>(plant->period_us()) * 1e-6;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      if (!slots[i].powered) continue;
      plant->command(i, slots[i].servo->control(plant->reading(i), t, period_s));
    }
    plant->step();
    next_physics += to_ns(plant->period_us());
  }

  void advance_to(TimeUs now_us_target) {
    const Ns target = to_ns(now_us_target);
    for (;;) {
      const Next n = next_event();
      if (n.ev == Ev::None || n.at > target) break;
      now = std::max(now, n.at);
      switch (n.ev) {
        case Ev::Expiry:
          remove_fault(std::string(faults[n.index].active.id));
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

  TimeUs next_event_us() const {
    const Next n = next_event();
    return n.ev == Ev::None ? kNever : to_us_ceil(n.at);
  }
};

Bus::Bus(BusConfig config, std::unique_ptr<physics::Plant> plant, servo::EepromStore& store, TimeUs now_us)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(plant), store, now_us)) {}

Bus::~Bus() = default;

void Bus::host_write(std::span<const std::uint8_t> bytes, TimeUs now_us, std::uint32_t host_baud) {
  advance_to(now_us);
  impl_->host_write(bytes, host_baud);
}

void Bus::advance_to(TimeUs now_us) { impl_->advance_to(now_us); }
TimeUs Bus::next_event_us() const { return impl_->next_event_us(); }
void Bus::set_output_sink(OutputSink sink) { impl_->sink = std::move(sink); }
const BusConfig& Bus::config() const { return impl_->config; }
const BusCounters& Bus::counters() const { return impl_->counters; }
std::size_t Bus::servo_count() const { return impl_->slots.size(); }
servo::Servo& Bus::servo(std::size_t slot) { return *impl_->slots.at(slot).servo; }
const servo::Servo& Bus::servo(std::size_t slot) const { return *impl_->slots.at(slot).servo; }
physics::Plant& Bus::plant() { return *impl_->plant; }
TimeUs Bus::now_us() const { return impl_->now_us(); }

std::vector<std::size_t> Bus::slots_of_id(std::uint8_t id) const { return impl_->slots_of_id(id); }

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
}

std::size_t Bus::power_id(std::uint8_t id, PowerAction action, TimeUs now_us) {
  advance_to(now_us);
  const auto slots = impl_->slots_of_id(id);
  for (std::size_t slot : slots) power(slot, action, now_us);
  return slots.size();
}

bool Bus::powered(std::size_t slot) const { return impl_->slots.at(slot).powered; }

void Bus::set_supply_mv(std::int32_t supply_mv, TimeUs now_us) {
  advance_to(now_us);
  impl_->env.supply_mv = supply_mv;
  impl_->plant->set_supply_mv(supply_mv);
}

void Bus::set_ambient_dc(std::int32_t ambient_dc, TimeUs now_us) {
  advance_to(now_us);
  impl_->env.ambient_dc = ambient_dc;
  impl_->plant->set_ambient_dc(ambient_dc);
}

const Environment& Bus::environment() const { return impl_->env; }

void Bus::set_external_torque_mnm(std::size_t slot, double torque_mnm, TimeUs now_us) {
  if (slot >= impl_->slots.size()) throw std::out_of_range("external torque: no slot " + std::to_string(slot));
  advance_to(now_us);
  impl_->slots[slot].direct_torque_mnm = torque_mnm;
  impl_->reapply({slot});
}

ActiveFault Bus::add_fault(const FaultSpec& spec, TimeUs now_us) {
  advance_to(now_us);
  return impl_->add_fault(spec);
}

bool Bus::remove_fault(std::string_view id, TimeUs now_us) {
  advance_to(now_us);
  return impl_->remove_fault(id);
}

void Bus::clear_faults(TimeUs now_us) {
  advance_to(now_us);
  while (!impl_->faults.empty()) impl_->remove_fault(std::string(impl_->faults.front().active.id));
}

std::vector<ActiveFault> Bus::faults() const {
  std::vector<ActiveFault> out;
  for (const auto& f : impl_->faults) out.push_back(f.active);
  return out;
}

void Bus::add_observer(BusObserver* observer) {
  if (observer && std::find(impl_->observers.begin(), impl_->observers.end(), observer) == impl_->observers.end())
    impl_->observers.push_back(observer);
}

void Bus::remove_observer(BusObserver* observer) { std::erase(impl_->observers, observer); }

}  // namespace lss::bus
