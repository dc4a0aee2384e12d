// Determinism and replay in virtual time. The live driver advances a bus at
// wall-clock-driven moments; these tests drive one bus with the same inputs
// at the same virtual times but very different advance steps (none between
// inputs, 1 ms, 37 µs, seeded random) and require the same servo→host bytes
// at the same times, with the kinematic plant and with MuJoCo on its worker
// thread. Then a session recorded with the Recorder replays identically, and
// a replay that diverges names the first differing byte.
#include "emulator/observe/record_replay.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <random>

#include "emulator/setup/bus_setup.hpp"
#include "emulator/observe/record_options.hpp"
#include "emulator/observe/recorder.hpp"

namespace lss::observe {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

struct OutByte {
  std::uint8_t byte;
  TimeUs at_us;
  bool operator==(const OutByte&) const = default;
};

/// One input at a virtual time.
struct Step {
  TimeUs t_us;
  std::function<void(bus::Bus&, TimeUs)> act;
};

Step send(TimeUs t, std::string text) {
  return {t, [text](bus::Bus& b, TimeUs now) { b.host_write(bytes_of(text), now, 115200); }};
}

/// Moves, queries, a broadcast query both servos answer at once (a
/// collision), random faults, a power cycle, a supply change, heat.
std::vector<Step> session() {
  std::vector<Step> s;
  s.push_back(send(60'000, "#1D900\r#2D-450\r"));
  s.push_back(send(80'000, "#1QD\r"));
  s.push_back(send(100'000, "#254QD\r"));
  s.push_back(send(300'000, "#1QD\r#2QD\r#1QC\r"));
  s.push_back({310'000, [](bus::Bus& b, TimeUs now) {
                 bus::FaultSpec f;
                 f.kind = bus::FaultKind::CorruptReply;
                 f.servo = 2;
                 f.probability = 0.5;
                 f.bit_flips = 3;
                 b.add_fault(f, now);
               }});
  for (int k = 0; k < 10; ++k) s.push_back(send(320'000 + k * 5'000, "#2QD\r"));
  s.push_back({400'000, [](bus::Bus& b, TimeUs now) { b.power(0, bus::PowerAction::Cycle, now); }});
  s.push_back({500'000, [](bus::Bus& b, TimeUs now) { b.set_supply_mv(7000, now); }});
  s.push_back(send(520'000, "#1QV\r#2QV\r#2QT\r"));
  s.push_back({600'000, [](bus::Bus& b, TimeUs now) {
                 bus::FaultSpec f;
                 f.kind = bus::FaultKind::Heat;
                 f.servo = 2;
                 f.watts = 20.0;
                 b.add_fault(f, now);
               }});
  s.push_back(send(700'000, "#2QT\r#2Q\r#1QD\r"));
  return s;
}
constexpr TimeUs kEndUs = 800'000;

daemon::Options two_servos(daemon::PhysicsKind physics) {
  daemon::Options o;
  o.physics = physics;
  o.boot_delay_s = 0.05;
  o.seed = 42;
  o.buses.front().ids = {1, 2};
  daemon::finalize(o);
  return o;
}

/// A bus built as the daemon builds it, with what it sends to the host.
struct Rig {
  explicit Rig(const daemon::Options& o) : opts(o) {
    const auto& bo = opts.buses.front();
    bus = daemon::make_bus(opts, bo, daemon::make_plant(opts, bo), store);
    bus->set_output_sink([this](std::span<const std::uint8_t> bytes, TimeUs at_us) {
      for (auto b : bytes) out.push_back({b, at_us});
    });
  }
  daemon::Options opts;
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::vector<OutByte> out;
};

/// Runs the session; `next_stop` gives the next advance_to time after `now` (0: none between inputs).
std::vector<OutByte> run(const daemon::Options& o, const std::function<TimeUs(TimeUs)>& next_stop) {
  Rig rig(o);
  auto steps = session();
  steps.push_back({kEndUs, [](bus::Bus& b, TimeUs now) { b.advance_to(now); }});
  TimeUs now = 0;
  for (const auto& st : steps) {
    if (next_stop)
      for (TimeUs t = next_stop(now); t < st.t_us; t = next_stop(t)) rig.bus->advance_to(t);
    st.act(*rig.bus, st.t_us);
    now = st.t_us;
  }
  return rig.out;
}

void expect_same_output_at_any_granularity(daemon::PhysicsKind physics) {
  const auto o = two_servos(physics);
  const auto coarse = run(o, {});
  ASSERT_GT(coarse.size(), 60u);
  EXPECT_EQ(run(o, [](TimeUs t) { return t + 1000; }), coarse) << "advancing every 1 ms";
  EXPECT_EQ(run(o, [](TimeUs t) { return t + 37; }), coarse) << "advancing every 37 us";
  std::mt19937_64 rng(3);
  EXPECT_EQ(run(o, [&rng](TimeUs t) { return t + 1 + static_cast<TimeUs>(rng() % 5000); }), coarse)
      << "advancing at random steps";
}

TEST(Determinism, OutputDoesNotDependOnAdvanceStepsKinematic) {
  expect_same_output_at_any_granularity(daemon::PhysicsKind::Kinematic);
}

TEST(Determinism, OutputDoesNotDependOnAdvanceStepsMujocoThreaded) {
  expect_same_output_at_any_granularity(daemon::PhysicsKind::Mujoco);
}

/// The session recorded from a rig, read back as replay reads it.
struct Recorded {
  Record record;
  std::vector<OutByte> live;
};

Recorded record_session(const daemon::Options& o) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("lss-replay-test-" + std::to_string(::getpid()) + ".rec")).string();
  Recorded r;
  {
    Rig rig(o);
    const auto& bc = rig.bus->config();
    RecordedBus rb{"bus0", {}, ""};
    for (const auto& sc : bc.servos) rb.eeproms.push_back({sc.serial, std::nullopt});
    Recorder rec(path);
    rec.add_bus(*rig.bus, rb);
    rec.start(options_to_json(o), o.seed, "2026-01-01T00:00:00Z");
    std::mt19937_64 rng(9);
    for (const auto& st : session()) {
      while (rig.bus->now_us() + 3000 < st.t_us) rig.bus->advance_to(rig.bus->now_us() + 1 + rng() % 3000);
      st.act(*rig.bus, st.t_us);
    }
    rig.bus->advance_to(kEndUs);
    EXPECT_EQ(rec.finish(), "");
    r.live = rig.out;
  }
  r.record = read_record(path);
  std::filesystem::remove(path);
  return r;
}

std::vector<OutByte> replay(const Record& rec, std::optional<Divergence>* divergence = nullptr) {
  Replayer rp(rec);
  std::vector<OutByte> out;
  rp.on_output([&out](std::size_t, std::span<const std::uint8_t> bytes, TimeUs at_us) {
    for (auto b : bytes) out.push_back({b, at_us});
  });
  rp.run({.speed = 1.0, .as_fast_as_possible = true});
  if (divergence) *divergence = rp.divergence();
  EXPECT_EQ(rp.out_bytes(0), out.size());
  return out;
}

TEST(Replay, ARecordedSessionReplaysIdentically) {
  for (auto physics : {daemon::PhysicsKind::Kinematic, daemon::PhysicsKind::Mujoco}) {
    const Recorded r = record_session(two_servos(physics));
    ASSERT_GT(r.live.size(), 60u);
    std::optional<Divergence> d;
    EXPECT_EQ(replay(r.record, &d), r.live);
    EXPECT_FALSE(d) << d->what;
  }
}

TEST(Replay, AReplayThatDivergesNamesTheFirstDifferentByte) {
  Recorded r = record_session(two_servos(daemon::PhysicsKind::Kinematic));
  // Pretend the live run had sent something else in its third output run.
  int runs = 0;
  std::uint64_t index = 0;
  for (auto& e : r.record.events) {
    if (!e.output) continue;
    if (++runs == 3) {
      e.bytes[0] = static_cast<char>(e.bytes[0] ^ 0x01);
      break;
    }
    index += e.bytes.size();
  }
  std::optional<Divergence> d;
  replay(r.record, &d);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->byte_index, index);
  EXPECT_NE(d->what.find("byte " + std::to_string(index) + ": replayed"), std::string::npos) << d->what;
}

TEST(Replay, AnInputMissingFromTheRecordShowsAsADivergence) {
  Recorded r = record_session(two_servos(daemon::PhysicsKind::Kinematic));
  auto it = std::find_if(r.record.events.begin(), r.record.events.end(),
                         [](const RecordEvent& e) { return !e.output && e.bytes == "#254QD\r"; });
  ASSERT_NE(it, r.record.events.end());
  r.record.events.erase(it);
  std::optional<Divergence> d;
  replay(r.record, &d);
  ASSERT_TRUE(d);
}

}  // namespace
}  // namespace lss::observe
