// Fuzz target: a whole bus in virtual time with the KinematicPlant. The input
// decodes into a bus (servos, baud, timing) and a timeline of host bytes at
// arbitrary times and bauds interleaved with control actions (faults, power,
// environment). Checked, not just "no crash": the host line's bytes all
// accounted for, the counters consistent with what the sink saw, every
// reply well-formed unless a fault, a power cut or a collision explains it,
// and every EEPROM image the servos save valid by the parameter table.
#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom.hpp"
#include "fuzz/fuzz_check.hpp"
#include "protocol/bauds.hpp"
#include "protocol/parameter_table.hpp"

namespace {

using namespace lss;

constexpr std::size_t kMaxHostBytes = 1024;      // bounds the run's virtual length
constexpr TimeUs kMaxStepUs = 200'000;
// Bounds the run's virtual length too: noise faults fill the line at up to
// baud/10 bytes a second each, several overlapping, and every noise byte is
// checked against every transmission it overlaps: 3.7 s of that (4 million
// collisions) took 0.65 s without sanitizers, a timeout under them. The
// faults are cleared before the tail for the same reason.
constexpr TimeUs kMaxRunUs = 1'500'000;
// Bounds the noise a run may make: the timeline ends (faults cleared, the tail
// drains the wire) once this many noise bytes went out. Every noise byte is an
// event checked against every transmission it overlaps; runs of 10 000-30 000
// noise bytes (a few overlapping noise faults for the whole 1.5 s) were a sixth
// of the campaign corpus and five sixths of its time, and what noise exercises
// (collisions with replies and with other noise, a host at another baud, every
// rate and kind of fault beside it) is reached within the first thousand.
constexpr std::uint64_t kMaxNoiseBytes = 1024;
// Steps of virtual time while a noise fault is active, so a run stops within
// a few dozen bytes of the noise bound.
constexpr TimeUs kNoiseStepUs = 5'000;
// Physics periods the input picks from. Ticks are most of a run's cost and not
// what this target explores, so the first (what the seeds get) is coarse; the
// bus must keep its invariants at any period a plant reports.
constexpr TimeUs kPlantPeriodsUs[] = {10'000, 1'000, 2'000, 20'000};

// A MemoryEepromStore that checks every image a servo saves.
class CheckingStore final : public servo::EepromStore {
 public:
  std::optional<servo::EepromImage> load(std::uint32_t serial) override { return inner_.load(serial); }
  void save(std::uint32_t serial, const servo::EepromImage& image) override {
    for (const auto& entry : image) {
      const auto* row = std::find_if(protocol::kParams.begin(), protocol::kParams.end(),
                                     [&](const protocol::ParamSpec& p) { return p.key == entry.first; });
      LSS_FUZZ_CHECK(row != protocol::kParams.end());  // a key the table knows
      LSS_FUZZ_CHECK(protocol::param_value_ok(*row, entry.second));
    }
    LSS_FUZZ_CHECK(image.count("id") == 1 && image.count("baud") == 1);
    inner_.save(serial, image);
  }

 private:
  servo::MemoryEepromStore inner_;
};

// Replies as a servo formats them: '*', digits, printable text, '\r'.
bool well_formed_replies(const std::vector<std::uint8_t>& out) {
  std::size_t i = 0;
  while (i < out.size()) {
    if (out[i++] != '*') return false;
    std::size_t digits = 0;
    while (i < out.size() && out[i] >= '0' && out[i] <= '9') ++i, ++digits;
    if (digits == 0 || digits > 3) return false;
    std::size_t text = 0;
    while (i < out.size() && out[i] != '\r') {
      if (out[i] < 0x20 || out[i] > 0x7e || out[i] == '*') return false;
      ++i, ++text;
    }
    if (i == out.size() || text == 0) return false;
    ++i;  // '\r'
  }
  return true;
}

std::uint32_t pick_baud(fuzz::Input& in) {
  const auto& bauds = protocol::kSupportedBauds;
  return bauds[in.byte() % bauds.size()];
}

struct Run {
  bool explained = false;  // a fault or a power cut may leave a reply malformed
  std::size_t host_bytes = 0;
  bool host_at_other_baud = false;
};

void add_fault(bus::Bus& b, fuzz::Input& in, TimeUs now, Run& run) {
  const auto kinds = bus::all_fault_kinds();
  bus::FaultSpec f;
  f.kind = kinds[in.byte() % kinds.size()];
  if (in.byte() & 1) f.servo = static_cast<std::uint8_t>(in.byte() % 8);
  f.probability = in.byte() / 255.0;
  if (in.byte() & 1) f.duration_us = static_cast<TimeUs>(in.u16()) * 100;
  f.bit_flips = 1 + in.byte() % 70;  // beyond the limit now and then: refused
  f.delay_ms = in.byte() % 300;
  // Noise up to 4000 B/s: plenty of collisions with replies; refused at low bauds
  // (9600: 960 B/s) and at 0. Up to 92160 B/s (921600) a run cost up to 75 ms
  // without sanitizers, 1.5 s under them, and the fuzzer kept choosing those.
  f.bytes_per_s = static_cast<std::int32_t>(in.u16() % 4000);
  f.torque_mnm = static_cast<std::int16_t>(in.u16()) * 4;
  f.watts = in.byte() * 5.0;
  f.offset_ddeg = static_cast<std::int16_t>(in.u16());
  f.as_id = in.byte();
  try {
    b.add_fault(f, now);
    run.explained = true;
  } catch (const std::invalid_argument&) {
    // refused with a message naming the field: what the API answers 400 to
  }
}

void action(bus::Bus& b, fuzz::Input& in, TimeUs now, Run& run) {
  switch (in.byte() % 6) {
    case 0:
      add_fault(b, in, now, run);
      break;
    case 1:
      if (in.byte() & 1) {
        b.clear_faults(now);
      } else {
        b.remove_fault("f" + std::to_string(in.byte() % 8), now);
      }
      break;
    case 2: {
      const auto a = static_cast<bus::PowerAction>(in.byte() % 3);
      if (a != bus::PowerAction::On) run.explained = true;
      b.power(in.byte() % b.servo_count(), a, now);
      break;
    }
    case 3:
      b.set_supply_mv(static_cast<std::int32_t>(in.u16() % 20000), now);
      break;
    case 4:
      b.set_ambient_dc(static_cast<std::int32_t>(in.u16() % 1500) - 400, now);
      break;
    default:
      b.set_external_torque_mnm(in.byte() % b.servo_count(), static_cast<std::int16_t>(in.u16()), now);
      break;
  }
}

bool noise_on(const bus::Bus& b) {
  const auto faults = b.faults();
  return std::any_of(faults.begin(), faults.end(),
                     [](const bus::ActiveFault& f) { return f.spec.kind == bus::FaultKind::Noise; });
}

/// Advances the bus from `now` to `to` (the same events as one advance_to),
/// in small steps while a noise fault is active; false, with `now` where it
/// stopped, once the run's noise bound is spent.
bool advance(bus::Bus& b, TimeUs& now, TimeUs to) {
  while (now < to) {
    if (b.counters().noise_bytes >= kMaxNoiseBytes) return false;
    now = noise_on(b) ? std::min(to, now + kNoiseStepUs) : to;
    b.advance_to(now);
  }
  return b.counters().noise_bytes < kMaxNoiseBytes;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(std::span<const std::uint8_t>(data, size));
  bus::BusConfig cfg;
  cfg.baud = pick_baud(in);
  cfg.timing = in.byte() & 1 ? bus::Timing::Fast : bus::Timing::Real;
  cfg.boot_delay_us = static_cast<TimeUs>(in.byte() % 4) * 10'000;
  cfg.seed = in.byte();
  const std::uint8_t shape = in.byte();
  const std::size_t n = 1 + shape % 4;
  for (std::size_t i = 0; i < n; ++i) cfg.servos.push_back({static_cast<std::uint8_t>(i), "LSS-ST1", 0});
  bus::KinematicPlantParams plant;
  plant.period_us = kPlantPeriodsUs[(shape / 4) % std::size(kPlantPeriodsUs)];
  CheckingStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(n, plant), store, 0);
  std::vector<std::uint8_t> out;
  b.set_output_sink([&](std::span<const std::uint8_t> bytes, TimeUs) {
    out.insert(out.end(), bytes.begin(), bytes.end());
    LSS_FUZZ_CHECK(out.size() < (1u << 22));  // bounded output for bounded input
  });

  Run run;
  TimeUs now = 0;
  while (!in.empty() && now < kMaxRunUs) {
    const TimeUs next = now + static_cast<TimeUs>(in.u16()) * 4 % kMaxStepUs;
    if (!advance(b, now, next)) break;  // the noise bound: the run ends here
    const std::uint8_t op = in.byte();
    if (op < 160) {
      auto bytes = in.bytes(64);
      if (run.host_bytes + bytes.size() > kMaxHostBytes) break;
      std::uint32_t baud = cfg.baud;
      if (op < 16) {
        baud = pick_baud(in);
        if (baud != cfg.baud) run.host_at_other_baud = true;
      }
      b.host_write(bytes, now, baud);
      run.host_bytes += bytes.size();
    } else {
      action(b, in, now, run);
    }
    b.advance_to(now);
  }
  if (!b.faults().empty()) {
    b.clear_faults(now);
    run.explained = true;
  }
  // Until every host byte still in flight (1 KiB at 9600 baud: ~1.1 s) has
  // arrived and every reply (delayed: < 300 ms) has gone out; a noise fault
  // may keep the line busy to the end.
  for (const TimeUs end = now + 1'500'000; now < end && !b.wire_idle();) {
    now += 10'000;
    b.advance_to(now);
  }

  const bus::BusCounters& c = b.counters();
  LSS_FUZZ_CHECK(c.bytes_in == run.host_bytes);  // the host line drops nothing
  LSS_FUZZ_CHECK(c.bytes_out == out.size());
  LSS_FUZZ_CHECK(c.frames_in <= c.bytes_in);
  LSS_FUZZ_CHECK(c.garbage_bytes <= c.bytes_in);
  // Each reply is counted once however many faults and collisions hit it.
  LSS_FUZZ_CHECK(c.replies_corrupted <= c.replies_out && c.replies_delayed <= c.replies_out &&
                 c.replies_truncated <= c.replies_out);
  if (!run.explained && c.collisions == 0 && c.replies_corrupted == 0 && !run.host_at_other_baud)
    LSS_FUZZ_CHECK(well_formed_replies(out));
  return 0;
}
