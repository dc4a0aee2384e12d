// The real-time driver of a bus (emulator/daemon/driver.*): what host_input
// hands over before it returns. No io_context is run and nothing sleeps: only
// what a call does synchronously is checked.
#include "emulator/daemon/driver.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/ostream_sink.h>

#include <sstream>

#include <chrono>
#include <string>
#include <vector>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/physics/threaded_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;

namespace {

/// A booted bus of six servos (IDs 0-5, no boot delay) behind a driver, and what the driver outputs.
struct Rig {
  explicit Rig(bus::Timing timing, std::uint32_t baud = 921600) {
    cfg.timing = timing;
    cfg.baud = baud;
    cfg.boot_delay_us = 0;
    for (std::uint8_t id = 0; id < 6; ++id) cfg.servos.push_back({id, "LSS-ST1", 0});
    bus = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, 0);
    auto log = std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
    driver = std::make_unique<daemon::BusDriver>(io, *bus, daemon::BusDriver::Clock::now(), log);
    driver->add_output([this](std::span<const std::uint8_t> bytes) { out.append(bytes.begin(), bytes.end()); });
    driver->start(daemon::BusDriver::Clock::now());
  }
  void write(const std::string& s) {
    driver->host_input(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), cfg.baud);
  }
  bus::BusConfig cfg;
  servo::MemoryEepromStore store;
  io::asio::io_context io;
  std::unique_ptr<bus::Bus> bus;
  std::unique_ptr<daemon::BusDriver> driver;
  std::string out;
};

const std::string kChainedRead =
    "#0QD0QC0QS0#1QD0QC0QS0#2QD0QC0QS0#3QD0QC0QS0#4QD0QC0QS0#5QD0QC0QS0\r";

std::string chained_answer() {
  std::string s;
  for (int id = 0; id < 6; ++id) {
    const std::string i = std::to_string(id);
    s += "*" + i + "QD0\r*" + i + "QC60\r*" + i + "QS0\r";
  }
  return s;
}

/// A reply byte: when it finished on the wire, and when the driver's wake-up handed it over.
struct HandOver {
  TimeUs finished = 0, handed = 0;
};

/// The driver's real-timing schedule played in virtual time until the wire is
/// idle: wake at next_wake_us() (checked against the bus's next event and the
/// deferral), run the bus to it. Returns every reply byte; counts the wake-ups.
std::vector<HandOver> play_wake_schedule(Rig& r, int& wakes) {
  struct Bytes : bus::BusObserver {
    bus::EventMask events() const override { return bus::kByteEvents; }
    void on_bytes(bus::Direction dir, std::span<const std::uint8_t> bytes, TimeUs at_us) override {
      if (dir == bus::Direction::ServosToHost) out.insert(out.end(), bytes.size(), HandOver{at_us, 0});
    }
    std::vector<HandOver> out;
  } seen;
  r.bus->add_observer(&seen);
  const daemon::DriverLimits limits;
  std::size_t handed = 0;
  while (!r.bus->wire_idle()) {
    const TimeUs wake = r.driver->next_wake_us(), next = r.bus->next_event_us();
    if (wake < next || wake > next + limits.defer_us) {  // before the next event, or an event run too late
      ADD_FAILURE() << "wake-up at " << wake << " for the next event at " << next;
      break;
    }
    r.bus->advance_to(wake);
    ++wakes;
    for (; handed < seen.out.size(); ++handed) seen.out[handed].handed = wake;
  }
  r.bus->remove_observer(&seen);
  return seen.out;
}

}  // namespace

TEST(Driver, FastTimingAnswersAChainedReadBeforeHostInputReturns) {
  Rig r(bus::Timing::Fast);
  r.write(kChainedRead);
  // Its 5.4 ms of real wire time is 5.4 us under fast timing: finished in the
  // same call, without a timer wake-up per microsecond of it.
  EXPECT_EQ(r.out, chained_answer());
  EXPECT_TRUE(r.bus->wire_idle());
  EXPECT_LE(r.bus->now_us(), r.driver->clock_now_us() + daemon::DriverLimits{}.fast_lookahead_us);
}

TEST(Driver, RealTimingKeepsTheWireOnTheClock) {
  Rig r(bus::Timing::Real);
  r.write(kChainedRead);
  // Nothing is due before the clock moves on: the first frame ends 6 bytes in,
  // its reply starts 150 µs later.
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(r.bus->wire_idle());
}

TEST(Driver, RealTimingHandsOverAReplysBytesInFewWakeUpsAndNoneLaterThanTheHold) {
  Rig r(bus::Timing::Real);
  r.write("#0QD0QC0QS0\r");  // 12 host bytes, then three replies (19 bytes) in a row: 31 wire events
  int wakes = 0;
  const std::vector<HandOver> bytes = play_wake_schedule(r, wakes);
  ASSERT_EQ(bytes.size(), 19u);
  for (std::size_t i = 0; i < bytes.size(); ++i)
    EXPECT_LE(bytes[i].handed - bytes[i].finished, daemon::DriverLimits{}.output_hold_us) << "byte " << i << " held too long";
  EXPECT_LE(wakes, 5) << "one wake-up per event would be 31";
}

TEST(Driver, RealTimingHoldsNoByteWhenTheNextIsFurtherAwayThanTheHold) {
  // At 115200 a byte lasts 86.8 µs, longer than the hold: each leaves at its own time.
  Rig r(bus::Timing::Real, 115200);
  r.write("#0QD\r");
  int wakes = 0;
  const std::vector<HandOver> bytes = play_wake_schedule(r, wakes);
  ASSERT_EQ(bytes.size(), 6u);  // *0QD0\r
  for (std::size_t i = 0; i < bytes.size(); ++i) EXPECT_EQ(bytes[i].handed, bytes[i].finished) << "byte " << i;
}

TEST(Driver, FastTimingWakesAtTheNextEvent) {
  Rig r(bus::Timing::Fast);
  r.write("#0QD\r");
  EXPECT_EQ(r.driver->next_wake_us(), r.bus->next_event_us());
}

TEST(Driver, CountsThePhysicsPeriodsItRunsLate) {
  // The clock says 100 ms have passed; the bus has run 95 ms of them. Of the
  // periods sync() runs now, those due more than 1 ms ago are late.
  Rig r(bus::Timing::Real);
  r.bus->advance_to(95'000);
  const std::uint64_t ticks_before = r.bus->counters().physics_ticks;
  r.driver->start(daemon::BusDriver::Clock::now() - std::chrono::milliseconds(100));
  r.driver->sync();
  const TimeUs clock_after = r.driver->clock_now_us();
  const std::uint64_t ran = r.bus->counters().physics_ticks - ticks_before;
  const std::uint64_t late = r.driver->stats().late_ticks;
  // Periods fall on whole milliseconds: 96..98 ms are due more than 1 ms
  // before a clock of at least 100 ms; any period due before the clock read
  // after sync() minus 1 ms may be.
  EXPECT_GE(late, 3u);
  EXPECT_LE(late, static_cast<std::uint64_t>((clock_after - 1'000) / 1'000 - 95));
  EXPECT_GT(ran, late) << "the periods of the last millisecond are on time";
}

TEST(Driver, AMujocoBusStepsOnTheIoThreadWhileTheHostIsQuiet) {
  bus::BusConfig cfg;
  cfg.boot_delay_us = 0;
  cfg.servos.push_back({0, "LSS-ST1", 0});
  servo::MemoryEepromStore store;
  auto plant = std::make_unique<physics::ThreadedPlant>(std::make_unique<bus::KinematicPlant>(1));
  physics::ThreadedPlant* threaded = plant.get();
  bus::Bus bus(cfg, std::move(plant), store, 0);
  io::asio::io_context io;
  daemon::BusDriver driver(io, bus, daemon::BusDriver::Clock::now(),
                           std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>()));
  // The clock says 200 ms have passed and nobody has talked: the first wake-up
  // runs them and moves the steps to the I/O thread.
  driver.start(daemon::BusDriver::Clock::now() - std::chrono::milliseconds(200));
  // A slow machine yields to I/O while catching up: the rest is a posted handler, run here.
  for (int i = 0; i < 1000 && io.poll() != 0; ++i) {
  }
  EXPECT_TRUE(threaded->is_inline());
  EXPECT_EQ(driver.stats().steps_moved_inline, 1u);
  const std::string q = "#0QD\r";
  driver.host_input(std::span(reinterpret_cast<const std::uint8_t*>(q.data()), q.size()), cfg.baud);
  EXPECT_FALSE(threaded->is_inline()) << "a host is talking: the steps go back to the physics thread";
  EXPECT_EQ(driver.stats().steps_moved_to_worker, 1u);
  EXPECT_GT(threaded->steps_started(), 150u);
}

TEST(Driver, AQuietBusRunsItsPeriodsInBatchesAndTheHostEndsThem) {
  // Nobody has talked for 200 ms: the bus is quiet and nothing is on the wire,
  // so its next wake-up waits quiet_defer_us past the next period.
  Rig r(bus::Timing::Real);
  const daemon::DriverLimits limits;
  const auto t0 = daemon::BusDriver::Clock::now() - std::chrono::milliseconds(200);
  r.driver->start(t0);
  for (int i = 0; i < 1000 && r.io.poll() != 0; ++i) {
  }
  ASSERT_TRUE(r.bus->wire_idle());
  EXPECT_EQ(r.driver->next_wake_us(), r.bus->next_event_us() + limits.quiet_defer_us);

  // The clock reads 2.5 ms past the bus (the wake-up comes that late, as
  // batching means it to): those periods run now and are not counted late,
  // which at the ordinary deferral (200 us) one of them would be. Set from the
  // bus's time, not from t0: however long the machine took to get here.
  const std::uint64_t late0 = r.driver->stats().late_ticks, ticks0 = r.bus->counters().physics_ticks;
  r.driver->start(daemon::BusDriver::Clock::now() - std::chrono::microseconds(r.bus->now_us() + 2'500));
  EXPECT_GE(r.bus->counters().physics_ticks - ticks0, 2u);
  EXPECT_EQ(r.driver->stats().late_ticks, late0) << "a quiet bus's batched periods counted as late";

  // The host talks: from then on every event runs within the ordinary deferral.
  r.write("#0QD\r");
  int wakes = 0;
  const std::vector<HandOver> bytes = play_wake_schedule(r, wakes);  // fails on a wake-up past defer_us
  EXPECT_EQ(bytes.size(), 6u);  // *0QD0\r
  EXPECT_LE(r.driver->next_wake_us(), r.bus->next_event_us() + limits.defer_us);
}

TEST(Driver, ABusTheHostTalksToDoesNotBatch) {
  Rig r(bus::Timing::Real);
  r.write("#0QD\r");
  int wakes = 0;
  play_wake_schedule(r, wakes);
  ASSERT_TRUE(r.bus->wire_idle());
  // The wire is idle but the host spoke a moment ago: the next period runs on time.
  const TimeUs next = r.bus->next_event_us();
  EXPECT_LE(r.driver->next_wake_us(), next + daemon::DriverLimits{}.defer_us);
}

TEST(Driver, AQuietBusBehindByItsBatchingPlusLessThanTheWarningIsNotReportedBehind) {
  // "physics behind real time" means behind by more than the driver means to
  // be: a quiet bus 21.5 ms behind is 18.5 ms beyond its 3 ms batching.
  bus::BusConfig cfg;
  cfg.boot_delay_us = 0;
  cfg.servos.push_back({0, "LSS-ST1", 0});
  servo::MemoryEepromStore store;
  bus::Bus bus(cfg, std::make_unique<bus::KinematicPlant>(1), store, 0);
  io::asio::io_context io;
  std::ostringstream log;
  auto logger = std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::ostream_sink_mt>(log));
  daemon::BusDriver driver(io, bus, daemon::BusDriver::Clock::now(), logger);
  const auto t0 = daemon::BusDriver::Clock::now() - std::chrono::milliseconds(200);
  driver.start(t0);  // the first catch-up (200 ms behind: reported), then quiet
  for (int i = 0; i < 1000 && io.poll() != 0; ++i) {
  }
  ASSERT_NE(log.str().find("behind real time"), std::string::npos);
  log.str("");
  // Past the warnings' rate limit (5 s), with the bus 21.5 ms behind the clock: not reported.
  using std::chrono::microseconds;
  bus.advance_to(5'300'000);
  driver.start(daemon::BusDriver::Clock::now() - microseconds(bus.now_us() + 21'500));
  EXPECT_EQ(log.str().find("behind real time"), std::string::npos) << log.str();
  // 25 ms behind is 22 ms beyond the batching: reported.
  driver.start(daemon::BusDriver::Clock::now() - microseconds(bus.now_us() + 25'000));
  EXPECT_NE(log.str().find("behind real time"), std::string::npos);
}
