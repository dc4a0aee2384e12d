// Unit tests of the wire model (timing, queues, collisions, baud mismatch),
// power, faults, observers and persistence across a re-created Bus. Virtual
// time only; the KinematicPlant stands in for physics.
#include "emulator/bus/bus.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom.hpp"
#include "emulator/servo/eeprom_store.hpp"
#include "emulator/servo/servo.hpp"
#include "protocol/frame.hpp"

using namespace lss;
using bus::Bus;
using bus::BusConfig;

namespace {

constexpr TimeUs kBooted = 1'300'000;  // after the default 1.25 s boot silence

struct OutByte {
  char c;
  TimeUs at;
};

/// A bus of servos with the given IDs and a recorder of what the host receives.
class Rig {
 public:
  explicit Rig(std::vector<std::uint8_t> ids, bus::Timing timing = bus::Timing::Real, std::uint64_t seed = 1,
               servo::EepromStore* store = nullptr) {
    cfg.timing = timing;
    cfg.seed = seed;
    for (auto id : ids) cfg.servos.push_back({id, "LSS-ST1", 0});
    make(store ? *store : memory, 0);
  }
  void make(servo::EepromStore& store, TimeUs at) {
    bus.reset();
    bus = std::make_unique<Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, at);
    bus->set_output_sink([this](std::span<const std::uint8_t> bytes, TimeUs at_us) {
      for (auto b : bytes) out.push_back({static_cast<char>(b), at_us});
    });
  }
  void send(const std::string& s, TimeUs at, std::uint32_t baud = 115200) {
    bus->host_write(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), at, baud);
  }
  std::string text() const {
    std::string s;
    for (auto& o : out) s += o.c;
    return s;
  }
  BusConfig cfg;
  servo::MemoryEepromStore memory;
  std::unique_ptr<Bus> bus;
  std::vector<OutByte> out;
};

/// Wire time of n bytes at 115200 baud, in µs (not rounded).
double wire_us(int n) { return n * 10.0 * 1e6 / 115200.0; }

}  // namespace

TEST(BusConfigTest, RejectsBadConfigurations) {
  servo::MemoryEepromStore store;
  BusConfig cfg;
  cfg.servos = {{5, "LSS-ST1", 0}};
  cfg.baud = 12345;
  EXPECT_THROW(Bus(cfg, std::make_unique<bus::KinematicPlant>(1), store), std::invalid_argument);
  cfg.baud = 115200;
  EXPECT_THROW(Bus(cfg, std::make_unique<bus::KinematicPlant>(2), store), std::invalid_argument);
  cfg.servos = {{5, "LSS-ST1", 42}, {6, "LSS-ST1", 42}};
  EXPECT_THROW(Bus(cfg, std::make_unique<bus::KinematicPlant>(2), store), std::invalid_argument);
  EXPECT_NO_THROW(Bus(cfg = BusConfig{.servos = {{5, "LSS-ST1", 0}}}, std::make_unique<bus::KinematicPlant>(1), store));
}

TEST(BusConfigTest, SupportedBauds) {
  EXPECT_EQ(bus::supported_bauds().size(), 11u);
  EXPECT_TRUE(bus::is_supported_baud(921600));
  EXPECT_TRUE(bus::is_supported_baud(9600));
  EXPECT_FALSE(bus::is_supported_baud(14400));
}

TEST(BusConfigTest, DerivedSerialsAreStableAndDistinct) {
  EXPECT_EQ(bus::derive_serial("bus0", 3), bus::derive_serial("bus0", 3));
  EXPECT_NE(bus::derive_serial("bus0", 3), bus::derive_serial("bus0", 4));
  EXPECT_GE(bus::derive_serial("x", 0), 10'000'000u);
  EXPECT_LE(bus::derive_serial("x", 254), 99'999'999u);
}

TEST(Wire, QueryAnsweredNoEarlierThanWireTimeAndLatency) {
  Rig r({5});
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 5'000);
  ASSERT_EQ(r.text(), "*5QID5\r");
  // 6 query bytes in, 150 µs latency, 7 reply bytes out.
  const double earliest_first = kBooted + wire_us(6) + 150 + wire_us(1);
  const double earliest_last = kBooted + wire_us(6) + 150 + wire_us(7);
  EXPECT_GE(r.out.front().at, earliest_first);
  EXPECT_GE(r.out.back().at, earliest_last);
  EXPECT_LE(r.out.back().at, earliest_last + 2);  // and no later: each byte is timed, not batched
  for (std::size_t i = 1; i < r.out.size(); ++i) EXPECT_GT(r.out[i].at, r.out[i - 1].at);
}

TEST(Wire, HostBurstArrivesAtWireSpeed) {
  Rig r({5});
  std::string burst(200, 'x');
  r.send(burst, kBooted);
  r.bus->advance_to(kBooted + 8'681);  // 100 bytes take 8680.6 µs
  EXPECT_EQ(r.bus->counters().bytes_in, 100u);
  r.bus->advance_to(kBooted + 20'000);
  EXPECT_EQ(r.bus->counters().bytes_in, 200u);
  EXPECT_EQ(r.bus->counters().garbage_bytes, 200u);
}

TEST(Wire, CommandHandledWhenItsLastByteArrivesWhateverTheBurst) {
  Rig r({5});
  r.send("#5QI", kBooted);
  r.send("D\r", kBooted + 10'000);  // the rest much later
  r.bus->advance_to(kBooted + 10'000 + 100);
  EXPECT_EQ(r.text(), "");
  r.bus->advance_to(kBooted + 12'000);
  EXPECT_EQ(r.text(), "*5QID5\r");
  EXPECT_GE(r.out.back().at, kBooted + 10'000 + wire_us(2) + 150 + wire_us(7));
}

TEST(Wire, FastTimingIsRealTimingWithTheWireSpedUp) {
  Rig real({5}), fast({5}, bus::Timing::Fast);
  for (Rig* r : {&real, &fast}) {
    r->send("#5QID\r", kBooted);
    r->bus->advance_to(kBooted + 5'000);
  }
  ASSERT_EQ(fast.text(), "*5QID5\r");
  // Real: 6 bytes in, 150 µs, 7 bytes out = 1278.5 µs; fast: a kFastTimingFactor-th of it, rounded up to the µs.
  const double real_us = wire_us(6) + 150 + wire_us(7);
  EXPECT_EQ(real.out.back().at, kBooted + static_cast<TimeUs>(std::ceil(real_us)));
  EXPECT_EQ(fast.out.back().at,
            kBooted + static_cast<TimeUs>(std::ceil(real_us / static_cast<double>(bus::kFastTimingFactor))));
  EXPECT_GT(fast.out.back().at, kBooted) << "sped up, not removed";
}

TEST(Wire, FastTimingAnswersAGroupLineToSeveralServosInOrder) {
  // Issue 11: with the wire's durations removed these replies collided into garbage.
  Rig r({0, 1}, bus::Timing::Fast);
  r.send("#0QD0QC0#0QS0#1QD\r", kBooted);
  r.bus->advance_to(kBooted + 100);
  EXPECT_EQ(r.text(), "*0QD0\r*0QC60\r*0QS0\r*1QD0\r");
  EXPECT_EQ(r.bus->counters().collisions, 0u);
}

TEST(Wire, FastTimingCollidesWhereRealTimingDoes) {
  auto run = [](bus::Timing timing) {
    Rig r({1, 2}, timing);
    r.send("#1QD\r#2QD\r", kBooted);  // written back to back: the replies overlap
    r.bus->advance_to(kBooted + 10'000);
    EXPECT_EQ(r.bus->counters().collisions, 1u);
    return r.text();
  };
  const std::string real = run(bus::Timing::Real);
  EXPECT_EQ(run(bus::Timing::Fast), real) << "same seed, same garbage";
}

TEST(Wire, BootSilenceIsKeptInFastTiming) {
  Rig r({5}, bus::Timing::Fast);
  r.send("#5QID\r", 1'000'000);
  r.bus->advance_to(1'200'000);
  EXPECT_EQ(r.text(), "");
}

TEST(Wire, OwnRepliesQueueInOrderWithoutCollision) {
  Rig r({5});
  r.send("#5QID\r#5QN\r#5QMS\r", kBooted);
  r.bus->advance_to(kBooted + 10'000);
  const std::string t = r.text();
  EXPECT_EQ(t.substr(0, 7), "*5QID5\r");
  EXPECT_EQ(t.substr(t.size() - 13), "*5QMSLSS-ST1\r") << t;
  EXPECT_EQ(r.bus->counters().collisions, 0u);
  EXPECT_EQ(r.bus->counters().replies_out, 3u);
}

TEST(Wire, TwoServosSameIdCollideDeterministically) {
  auto run = [](std::uint64_t seed) {
    Rig r({5, 5}, bus::Timing::Real, seed);
    r.send("#5QID\r", kBooted);
    r.bus->advance_to(kBooted + 5'000);
    EXPECT_EQ(r.bus->counters().collisions, 1u);
    EXPECT_EQ(r.bus->counters().replies_corrupted, 2u);
    return r.text();
  };
  const std::string a = run(1);
  EXPECT_NE(a, "*5QID5\r");
  EXPECT_EQ(a.size(), 7u) << "aligned replies merge into one stream of the same length";
  EXPECT_EQ(run(1), a) << "same seed, same garbage";
}

TEST(Wire, AReplyBothCorruptedAndCollidedCountsOnce) {
  // Found by fuzz_bus: a corrupt_reply fault and a collision on the same
  // reply counted it twice, and two delay faults delayed it "twice".
  Rig r({5, 5});
  bus::FaultSpec corrupt;
  corrupt.kind = bus::FaultKind::CorruptReply;
  r.bus->add_fault(corrupt, 0);
  r.bus->add_fault(corrupt, 0);
  bus::FaultSpec delay;
  delay.kind = bus::FaultKind::DelayReply;
  delay.delay_ms = 1;
  r.bus->add_fault(delay, 0);
  r.bus->add_fault(delay, 0);
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 20'000);
  const auto& c = r.bus->counters();
  EXPECT_EQ(c.replies_out, 2u);
  EXPECT_EQ(c.collisions, 1u);
  EXPECT_EQ(c.replies_corrupted, 2u) << "each reply once";
  EXPECT_EQ(c.replies_delayed, 2u) << "each reply once";
}

TEST(Wire, ADroppedReplyCountsOnlyAsDropped) {
  Rig r({5});
  bus::FaultSpec corrupt;
  corrupt.kind = bus::FaultKind::CorruptReply;
  r.bus->add_fault(corrupt, 0);
  bus::FaultSpec drop;
  drop.kind = bus::FaultKind::DropReply;
  r.bus->add_fault(drop, 0);
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.text(), "");
  EXPECT_EQ(r.bus->counters().replies_dropped, 1u);
  EXPECT_EQ(r.bus->counters().replies_corrupted, 0u);
  EXPECT_EQ(r.bus->counters().replies_out, 0u);
}

TEST(Wire, AServoAnsweringWhileAnotherSendsCollides) {
  Rig r({1, 2});
  // The host asks servo 2 before servo 1's reply has ended.
  r.send("#1QMS\r", kBooted);
  r.send("#2QID\r", kBooted + 900);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.bus->counters().collisions, 1u);
  const std::string t = r.text();
  EXPECT_EQ(t.rfind("*1QMS", 0), 0u) << "the reply is clean until the overlap";
  EXPECT_NE(t, "*1QMSLSS-ST1\r*2QID2\r");
  EXPECT_LT(t.size(), 13u + 7u) << "overlapping bytes merge";
}

TEST(Wire, RepliesOfDifferentServosInTurnDoNotCollide) {
  Rig r({1, 2});
  r.send("#1QID\r", kBooted);
  r.send("#2QID\r", kBooted + 3'000);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.text(), "*1QID1\r*2QID2\r");
  EXPECT_EQ(r.bus->counters().collisions, 0u);
}

TEST(Wire, ServoAtAnotherBaudHearsGarbageAndStaysSilent) {
  Rig r({5});
  r.send("#5QID\r", kBooted, 9600);
  r.bus->advance_to(kBooted + 50'000);
  EXPECT_EQ(r.text(), "");
  EXPECT_EQ(r.bus->counters().frames_unheard, 1u);
  r.send("#5QID\r", kBooted + 50'000, 115200);
  r.bus->advance_to(kBooted + 60'000);
  EXPECT_EQ(r.text(), "*5QID5\r");
}

TEST(Wire, WhoHearsAFrameFollowsEachServosBaudIdAliasAndPower) {
  // The bus keeps what every servo listens to between frames: each change below
  // must reach the next frame (who answers, and frames_unheard for a servo
  // addressed at another baud).
  Rig r({5, 6});
  TimeUs t = kBooted;
  auto unheard = [&] { return r.bus->counters().frames_unheard; };
  r.send("#5CB9600\r", t);
  r.bus->power(0, bus::PowerAction::Cycle, t += 10'000);  // a power cycle, not a RESET, makes it listen at 9600
  t += kBooted;
  r.send("#5QID\r", t);
  r.bus->advance_to(t += 10'000);
  EXPECT_EQ(r.text(), "") << "servo 5 now listens at 9600";
  EXPECT_EQ(unheard(), 1u);
  r.send("#5QID\r", t, 9600);
  r.bus->advance_to(t += 50'000);
  EXPECT_EQ(r.text(), "*5QID5\r");
  // An alias taken at 115200 counts a 9600 frame to it as unheard.
  bus::FaultSpec dup;
  dup.kind = bus::FaultKind::DuplicateId;
  dup.servo = 6;
  dup.as_id = 7;
  const auto fault = r.bus->add_fault(dup, t);
  r.send("#7QID\r", t);
  r.bus->advance_to(t += 10'000);
  EXPECT_EQ(r.text(), "*5QID5\r*6QID6\r") << "servo 6 answers to its alias";
  r.send("#7QID\r", t, 9600);
  r.bus->advance_to(t += 50'000);
  EXPECT_EQ(unheard(), 2u) << "servo 6 at 115200 missed a frame to its alias";
  r.bus->remove_fault(fault.id, t);
  r.send("#7QID\r", t, 9600);
  r.bus->advance_to(t += 50'000);
  EXPECT_EQ(unheard(), 2u) << "without the fault nobody is 7";
  r.send("#6QID\r", t, 9600);
  r.bus->advance_to(t += 50'000);
  EXPECT_EQ(unheard(), 3u);
  r.bus->power(1, bus::PowerAction::Off, t);
  r.send("#6QID\r", t, 9600);
  r.bus->advance_to(t += 50'000);
  EXPECT_EQ(unheard(), 3u) << "an unpowered servo hears nothing, missed or not";
  r.bus->power(1, bus::PowerAction::On, t);
  r.send("#6QID\r", t += kBooted);
  r.bus->advance_to(t += 10'000);
  EXPECT_EQ(r.text(), "*5QID5\r*6QID6\r*6QID6\r");
}

TEST(Wire, BaudChangeMidFrameLosesThatFrame) {
  Rig r({5});
  r.send("#5Q", kBooted, 115200);
  r.send("ID\r", kBooted + 1000, 9600);
  r.send("ID\r", kBooted + 10'000, 115200);
  r.bus->advance_to(kBooted + 20'000);
  EXPECT_EQ(r.text(), "") << "the 115200 parser lost sync when 9600 bytes crossed it";
}

TEST(Wire, TheHostLineDropsNothingItIsGiven) {
  // 1 MiB written at once (far past what an endpoint lets in flight): every
  // byte arrives at its wire time, and a query behind them is answered once
  // they have all crossed.
  Rig r({5});
  std::string big(1 << 20, 'x');
  r.send(big + "#5QID\r", kBooted);
  EXPECT_EQ(r.bus->host_bytes_in_flight(), big.size() + 6);
  const TimeUs wire_end = kBooted + static_cast<TimeUs>((big.size() + 6) * 10'000'000ull / 115200);
  r.bus->advance_to(wire_end - 100);
  EXPECT_GT(r.bus->host_bytes_in_flight(), 0u);
  EXPECT_EQ(r.text(), "");
  r.bus->advance_to(wire_end + 10'000);
  EXPECT_EQ(r.bus->host_bytes_in_flight(), 0u);
  EXPECT_EQ(r.bus->counters().bytes_in, big.size() + 6);
  EXPECT_EQ(r.text(), "*5QID5\r");
}

TEST(Wire, BytesAtZeroBaudNeverReachTheLine) {
  Rig r({5});
  r.send("#5Q", kBooted, 0);  // B0: a hung-up line carries no character
  r.send("ID\r", kBooted + 1000);
  EXPECT_EQ(r.bus->host_bytes_in_flight(), 3u);
  r.bus->advance_to(kBooted + 20'000);
  EXPECT_EQ(r.text(), "");
  EXPECT_EQ(r.bus->counters().bytes_in, 6u);
  EXPECT_GE(r.bus->counters().garbage_bytes, 3u);
}

TEST(Scheduler, ServoTimersRunInOrderWhicheverServoChangesItsTimer) {
  // The bus keeps the earliest servo timer between events and updates it
  // from the one servo a frame or a tick touched. Servo 1 is power-cycled at
  // 1.3 s (boot ends 2.55 s); servo 0 is RESET at 1.8 s (boot ends about
  // 3.05 s): the later RESET must not hide servo 1's earlier end of boot.
  Rig r({0, 1});
  r.bus->advance_to(kBooted);
  r.bus->power(1, bus::PowerAction::Cycle, kBooted);
  r.send("#0RESET\r", 1'800'000);
  r.bus->advance_to(2'600'000);
  r.send("#1QID\r", 2'600'000);
  r.bus->advance_to(2'700'000);
  EXPECT_EQ(r.text(), "*1QID1\r");
  r.send("#0QID\r", 2'700'000);  // 0 is still booting
  r.bus->advance_to(2'800'000);
  EXPECT_EQ(r.text(), "*1QID1\r");
  r.send("#0QID\r", 3'100'000);
  r.bus->advance_to(3'200'000);
  EXPECT_EQ(r.text(), "*1QID1\r*0QID0\r");
}

TEST(Scheduler, NextEventIsAtMostOnePhysicsPeriodAway) {
  Rig r({5});
  r.bus->advance_to(10'000);
  EXPECT_LE(r.bus->next_event_us(), 11'000);
  EXPECT_GT(r.bus->next_event_us(), 10'000);
  r.bus->power(0, bus::PowerAction::Off, 10'000);
  EXPECT_EQ(r.bus->next_event_us(), kNever);
}

TEST(Power, OffCutsAReplyAndCycleBringsBootSilence) {
  Rig r({5});
  r.send("#5QMS\r", kBooted);
  r.bus->advance_to(kBooted + 900);  // the reply has started
  const std::size_t before = r.out.size();
  r.bus->power(0, bus::PowerAction::Off, kBooted + 900);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.out.size(), before);
  EXPECT_FALSE(r.bus->powered(0));
  r.bus->power(0, bus::PowerAction::Cycle, 2'000'000);
  r.send("#5QID\r", 2'000'000 + 1'000'000);
  r.bus->advance_to(3'100'000);
  EXPECT_EQ(r.out.size(), before) << "deaf during the boot delay";
  r.send("#5QID\r", 3'300'000);
  r.bus->advance_to(3'310'000);
  EXPECT_EQ(r.text().substr(before), "*5QID5\r");
}

TEST(Power, ByIdReachesEverySlotWithThatId) {
  Rig r({5, 5, 6});
  EXPECT_EQ(r.bus->power_id(5, bus::PowerAction::Off, 1000), 2u);
  EXPECT_FALSE(r.bus->powered(0));
  EXPECT_FALSE(r.bus->powered(1));
  EXPECT_TRUE(r.bus->powered(2));
  EXPECT_EQ(r.bus->power_id(9, bus::PowerAction::Off, 1000), 0u);
}

TEST(Environment, IsForwardedToThePlant) {
  Rig r({5});
  r.bus->set_supply_mv(6000, 1000);
  r.bus->advance_to(5000);
  EXPECT_EQ(r.bus->environment().supply_mv, 6000);
  EXPECT_NEAR(r.bus->plant().reading(0).bus_voltage_v, 6.0, 1e-9);
  r.bus->set_ambient_dc(400, 6000);
  r.bus->advance_to(8000);
  EXPECT_NEAR(r.bus->plant().reading(0).case_temp_c, 40.0, 1e-9);
}

TEST(Faults, ValidationNamesTheField) {
  Rig r({5});
  auto expect_field = [&](bus::FaultSpec spec, const std::string& field) {
    try {
      r.bus->add_fault(spec, 0);
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  bus::FaultSpec s;
  s.probability = 1.5;
  expect_field(s, "probability");
  s = {};
  s.kind = bus::FaultKind::CorruptReply;
  s.bit_flips = 0;
  expect_field(s, "bit_flips");
  s = {};
  s.kind = bus::FaultKind::DelayReply;
  expect_field(s, "delay_ms");
  s = {};
  s.kind = bus::FaultKind::Noise;
  s.bytes_per_s = 20'000;  // more than 11520 B/s the line carries
  expect_field(s, "bytes_per_s");
  s = {};
  s.servo = 9;
  expect_field(s, "servo");
  s = {};
  s.kind = bus::FaultKind::DuplicateId;
  expect_field(s, "servo");
  s.servo = 5;
  s.as_id = 5;
  expect_field(s, "as");
  s = {};
  s.kind = bus::FaultKind::Block;
  s.probability = 0.5;
  expect_field(s, "probability");
  s = {};
  s.duration_us = 0;
  expect_field(s, "duration_ms");
  EXPECT_TRUE(r.bus->faults().empty());
}

TEST(Faults, IdsCountUpAndRemoveWorks) {
  Rig r({5});
  bus::FaultSpec s;
  EXPECT_EQ(r.bus->add_fault(s, 0).id, "f1");
  EXPECT_EQ(r.bus->add_fault(s, 0).id, "f2");
  EXPECT_TRUE(r.bus->remove_fault("f1", 0));
  EXPECT_FALSE(r.bus->remove_fault("f1", 0));
  EXPECT_EQ(r.bus->add_fault(s, 0).id, "f3");
  ASSERT_EQ(r.bus->faults().size(), 2u);
  r.bus->clear_faults(0);
  EXPECT_TRUE(r.bus->faults().empty());
}

TEST(Faults, DropReplyThenRemovedRestoresReplies) {
  Rig r({5});
  bus::FaultSpec s;
  s.kind = bus::FaultKind::DropReply;
  s.servo = 5;
  auto f = r.bus->add_fault(s, 0);
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  EXPECT_EQ(r.text(), "");
  EXPECT_EQ(r.bus->counters().replies_dropped, 1u);
  r.bus->remove_fault(f.id, kBooted + 5000);
  r.send("#5QID\r", kBooted + 5000);
  r.bus->advance_to(kBooted + 10000);
  EXPECT_EQ(r.text(), "*5QID5\r");
}

TEST(Faults, ProbabilityIsSeededAndRepeatable) {
  auto run = [](std::uint64_t seed) {
    Rig r({5}, bus::Timing::Fast, seed);
    bus::FaultSpec s;
    s.kind = bus::FaultKind::DropReply;
    s.probability = 0.5;
    r.bus->add_fault(s, 0);
    for (int i = 0; i < 200; ++i) r.send("#5QID\r", kBooted + i * 1000);
    r.bus->advance_to(kBooted + 300'000);
    return r.bus->counters().replies_dropped;
  };
  const auto a = run(7);
  EXPECT_EQ(run(7), a);
  EXPECT_GT(a, 60u);
  EXPECT_LT(a, 140u);
}

TEST(Faults, DelayTruncateCorrupt) {
  {
    Rig r({5});
    bus::FaultSpec s;
    s.kind = bus::FaultKind::DelayReply;
    s.delay_ms = 30;
    r.bus->add_fault(s, 0);
    r.send("#5QID\r", kBooted);
    r.bus->advance_to(kBooted + 30'000);
    EXPECT_EQ(r.text(), "");
    r.bus->advance_to(kBooted + 40'000);
    EXPECT_EQ(r.text(), "*5QID5\r");
  }
  {
    Rig r({5});
    bus::FaultSpec s;
    s.kind = bus::FaultKind::TruncateReply;
    r.bus->add_fault(s, 0);
    r.send("#5QID\r", kBooted);
    r.bus->advance_to(kBooted + 10'000);
    const std::string t = r.text();
    EXPECT_GE(t.size(), 1u);
    EXPECT_LT(t.size(), 7u);
    EXPECT_EQ(std::string("*5QID5\r").substr(0, t.size()), t);
  }
  {
    Rig r({5});
    bus::FaultSpec s;
    s.kind = bus::FaultKind::CorruptReply;
    s.bit_flips = 3;
    r.bus->add_fault(s, 0);
    r.send("#5QID\r", kBooted);
    r.bus->advance_to(kBooted + 10'000);
    const std::string t = r.text(), clean = "*5QID5\r";
    ASSERT_EQ(t.size(), clean.size());
    int flipped = 0;
    for (std::size_t i = 0; i < t.size(); ++i) flipped += __builtin_popcount(static_cast<unsigned char>(t[i] ^ clean[i]));
    EXPECT_EQ(flipped, 3);
  }
}

TEST(Faults, DurationExpiresInTheScheduler) {
  Rig r({5});
  bus::FaultSpec s;
  s.kind = bus::FaultKind::Silent;
  s.duration_us = 100'000;
  r.bus->add_fault(s, kBooted);
  r.send("#5QID\r", kBooted + 10'000);
  r.bus->advance_to(kBooted + 100'000);
  EXPECT_EQ(r.text(), "");
  EXPECT_EQ(r.bus->faults().size(), 0u) << "expired at added + duration";
  r.send("#5QID\r", kBooted + 100'000);
  r.bus->advance_to(kBooted + 110'000);
  EXPECT_EQ(r.text(), "*5QID5\r");
}

TEST(Faults, NoiseReachesTheHostAtItsRate) {
  Rig r({5});
  bus::FaultSpec s;
  s.kind = bus::FaultKind::Noise;
  s.bytes_per_s = 100;
  r.bus->add_fault(s, 0);
  r.bus->advance_to(1'001'000);  // the 100th byte starts at 1 s
  EXPECT_EQ(r.bus->counters().noise_bytes, 100u);
  EXPECT_EQ(r.out.size(), 100u);
}

TEST(Faults, NoiseSendsOneByteAtATimeAtTheHostsBaud) {
  // Found by fuzz_bus: at the bus's capacity (11520 B/s at 115200) but with
  // the host at 9600 (1.04 ms a byte), bytes of one noise fault overlapped
  // each other: hundreds in flight, each checked against all the others.
  Rig r({5});
  r.send("x", 0, 9600);  // the host's present baud
  bus::FaultSpec s;
  s.kind = bus::FaultKind::Noise;
  s.bytes_per_s = 11'520;
  r.bus->add_fault(s, 10'000);
  r.bus->advance_to(1'010'000);
  EXPECT_LE(r.bus->counters().noise_bytes, 961u) << "at most 960 bytes a second at 9600";
  EXPECT_GE(r.bus->counters().noise_bytes, 950u);
  EXPECT_EQ(r.bus->counters().collisions, 0u) << "one source does not collide with itself";
}

TEST(Faults, DuplicateIdMakesRepliesCollide) {
  Rig r({5, 6});
  bus::FaultSpec s;
  s.kind = bus::FaultKind::DuplicateId;
  s.servo = 6;
  s.as_id = 5;
  r.bus->add_fault(s, 0);
  EXPECT_EQ(r.bus->slots_of_id(5).size(), 2u);
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  EXPECT_EQ(r.bus->counters().collisions, 1u);
  r.bus->clear_faults(kBooted + 5000);
  r.send("#5QID\r", kBooted + 5000);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.text().substr(r.text().size() - 7), "*5QID5\r");
}

TEST(Faults, PhysicalKindsReachThePlant) {
  Rig r({5});
  auto& plant = dynamic_cast<bus::KinematicPlant&>(r.bus->plant());
  bus::FaultSpec s;
  s.kind = bus::FaultKind::Block;
  auto f1 = r.bus->add_fault(s, 0);
  s.kind = bus::FaultKind::ExternalTorque;
  s.torque_mnm = 300;
  r.bus->add_fault(s, 0);
  r.bus->add_fault(s, 0);
  s.kind = bus::FaultKind::Heat;
  s.watts = 2.5;
  r.bus->add_fault(s, 0);
  EXPECT_TRUE(plant.blocked(0));
  EXPECT_DOUBLE_EQ(plant.external_torque_mnm(0), 600.0);
  EXPECT_DOUBLE_EQ(plant.extra_heat_w(0), 2.5);
  r.bus->set_external_torque_mnm(0, 50, 0);
  EXPECT_DOUBLE_EQ(plant.external_torque_mnm(0), 650.0);
  r.bus->remove_fault(f1.id, 0);
  EXPECT_FALSE(plant.blocked(0));
  r.bus->clear_faults(0);
  EXPECT_DOUBLE_EQ(plant.external_torque_mnm(0), 50.0);
  EXPECT_DOUBLE_EQ(plant.extra_heat_w(0), 0.0);
}

namespace {
struct Tap : bus::BusObserver {
  std::string in, out, replies;
  int frames = 0, collisions = 0;
  void on_bytes(bus::Direction d, std::span<const std::uint8_t> b, TimeUs) override {
    (d == bus::Direction::HostToServos ? in : out).append(b.begin(), b.end());
  }
  void on_frame(const bus::FrameEvent&) override { ++frames; }
  void on_reply(const bus::ReplyEvent& e) override { replies.append(e.text); }
  void on_collision(const bus::CollisionEvent&) override { ++collisions; }
};
}  // namespace

TEST(Observers, SeeBothDirectionsFramesRepliesAndCollisions) {
  Rig r({5, 5});
  Tap tap;
  r.bus->add_observer(&tap);
  r.send("#5QID\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  EXPECT_EQ(tap.in, "#5QID\r");
  EXPECT_EQ(tap.out, r.text());
  EXPECT_EQ(tap.frames, 1);
  EXPECT_EQ(tap.replies, "*5QID5\r*5QID5\r") << "what each servo meant to say";
  EXPECT_EQ(tap.collisions, 1);
  r.bus->remove_observer(&tap);
  r.send("#5QID\r", kBooted + 5000);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(tap.frames, 1);
}

TEST(Persistence, SerialsAndEepromSurviveARecreatedBus) {
  namespace fs = std::filesystem;
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() / ("lss-bus-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  std::string serial_before;
  {
    servo::FileEepromStore store(dir);
    Rig r({5}, bus::Timing::Real, 1, &store);
    r.send("#5QN\r", kBooted);
    r.send("#5CID7\r", kBooted + 5000);
    r.bus->advance_to(kBooted + 10'000);
    serial_before = r.text();
    ASSERT_EQ(serial_before.rfind("*5QN", 0), 0u) << serial_before;
  }
  {
    servo::FileEepromStore store(dir);
    Rig r({5}, bus::Timing::Real, 1, &store);
    r.send("#7QN\r", kBooted);
    r.bus->advance_to(kBooted + 10'000);
    EXPECT_EQ(r.text(), "*7QN" + serial_before.substr(4)) << "same serial, new ID from the stored EEPROM";
  }
  fs::remove_all(dir);
}

// Bad input never crashes or hangs the bus, and it still answers afterwards.
TEST(Robustness, RandomBytesAtRandomBaudsThenAClearQuery) {
  Rig r({0, 5, 254 - 4});
  std::mt19937 gen(1234);
  TimeUs t = kBooted;
  const auto bauds = bus::supported_bauds();
  for (int burst = 0; burst < 300; ++burst) {
    std::string junk(gen() % 64, '\0');
    for (char& c : junk) {
      const unsigned pick = gen() % 4;
      c = pick == 0 ? '#' : pick == 1 ? "0123456789"[gen() % 10] : pick == 2 ? "QDLRESTCIBV\r\n "[gen() % 14] : static_cast<char>(gen());
    }
    r.send(junk, t, gen() % 8 == 0 ? bauds[gen() % bauds.size()] : 115200);
    t += 2'000;
    r.bus->advance_to(t);
  }
  // Whatever the junk configured (even a RESET or CB), power-cycle to a known state.
  for (std::size_t i = 0; i < r.bus->servo_count(); ++i) r.bus->power(i, bus::PowerAction::Off, t);
  r.memory = servo::MemoryEepromStore{};
  r.make(r.memory, t);
  r.out.clear();
  r.send("#5QID\r", t + kBooted);
  r.bus->advance_to(t + kBooted + 5000);
  EXPECT_EQ(r.text(), "*5QID5\r");
}

TEST(Robustness, TimeGoingBackwardsIsClamped) {
  Rig r({5});
  r.bus->advance_to(kBooted + 10'000);
  r.send("#5QID\r", kBooted);  // earlier than the bus: written now
  r.bus->advance_to(kBooted + 5'000);
  r.bus->advance_to(kBooted + 20'000);
  EXPECT_EQ(r.text(), "*5QID5\r");
  EXPECT_GE(r.out.front().at, kBooted + 10'000);
}

// Broadcast slots (emulator/bus/broadcast_slots.cpp): a host line of queries is
// unbounded, the replies a servo holds for its slot are not.
TEST(BroadcastSlots, HeldRepliesAreBoundedPerServoAndLine) {
  Rig r({1, 2});
  r.send("#254SLOTCOUNT2#1SLOT0#2SLOT1\r", kBooted);
  std::string line = "#254QID";
  for (int k = 1; k < 40; ++k) line += "0QID";
  r.send(line + "\r", kBooted + 10'000);
  r.bus->advance_to(kBooted + 200'000);
  std::string want;
  for (int k = 0; k < 32; ++k) want += "*1QID1\r";
  for (int k = 0; k < 32; ++k) want += "*2QID2\r";
  EXPECT_EQ(r.text(), want);
  EXPECT_EQ(r.bus->counters().collisions, 0u);
}

// At 921600 with the ROS 2 plugin's 18 servos: the 54 answers to one request
// line end about 8 ms after it, the slots back to back.
TEST(BroadcastSlots, EighteenServosAt921600AnswerInAbout8ms) {
  std::vector<std::uint8_t> ids;
  for (int leg = 1; leg <= 6; ++leg)
    for (int j = 1; j <= 3; ++j) ids.push_back(static_cast<std::uint8_t>(leg * 10 + j));
  Rig r(ids);
  r.cfg.baud = 921600;
  r.make(r.memory, 0);
  std::string slots = "#254SLOTCOUNT18";
  for (std::size_t k = 0; k < ids.size(); ++k) slots += "#" + std::to_string(ids[k]) + "SLOT" + std::to_string(k);
  r.send(slots + "\r", kBooted, 921600);
  const TimeUs t = kBooted + 20'000;
  r.send("#254QD0QC0QS\r", t, 921600);
  r.bus->advance_to(t + 50'000);
  std::string want;
  for (auto id : ids)
    for (const char* q : {"QD0", "QC60", "QS0"}) want += "*" + std::to_string(id) + q + "\r";
  EXPECT_EQ(r.text(), want);
  ASSERT_FALSE(r.out.empty());
  // 13 request bytes, 18 x 150 us, the replies' bytes at 10.85 us each.
  const double expect_us = (13.0 + static_cast<double>(want.size())) * 10.0 * 1e6 / 921600.0 + 18 * 150.0;
  EXPECT_NEAR(static_cast<double>(r.out.back().at - t), expect_us, 3.0);
  EXPECT_LT(r.out.back().at - t, 8'000);
}
