// The real-time driver of a bus (emulator/daemon/driver.*): what host_input
// hands over before it returns. No io_context is run and nothing sleeps: only
// what a call does synchronously is checked.
#include "emulator/daemon/driver.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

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
  // The driver's schedule played in virtual time: wake at next_wake_us(), run
  // the bus to it, and see when each reply byte left against when it finished.
  struct ReplyBytes : bus::BusObserver {
    bus::EventMask events() const override { return bus::kByteEvents; }
    void on_bytes(bus::Direction dir, std::span<const std::uint8_t> bytes, TimeUs at_us) override {
      if (dir == bus::Direction::ServosToHost) finished.insert(finished.end(), bytes.size(), at_us);
    }
    std::vector<TimeUs> finished;
  } replies;
  Rig r(bus::Timing::Real);
  r.bus->add_observer(&replies);
  const daemon::DriverLimits limits;
  r.write("#0QD0QC0QS0\r");  // 12 host bytes, then three replies (19 bytes) in a row: 31 wire events
  int wakes = 0;
  std::size_t seen = 0;
  while (!r.bus->wire_idle()) {
    const TimeUs wake = r.driver->next_wake_us(), next = r.bus->next_event_us();
    ASSERT_GE(wake, next);
    ASSERT_LE(wake, next + limits.defer_us) << "no event runs later than the deferral";
    r.bus->advance_to(wake);
    ++wakes;
    for (; seen < replies.finished.size(); ++seen)
      EXPECT_LE(wake - replies.finished[seen], limits.output_hold_us) << "byte " << seen << " held too long";
  }
  EXPECT_EQ(replies.finished.size(), 19u);
  EXPECT_LE(wakes, 5) << "one wake-up per event would be 31";
}

TEST(Driver, RealTimingHoldsNoByteWhenTheNextIsFurtherAwayThanTheHold) {
  // At 115200 a byte lasts 86.8 µs, longer than the hold: each leaves at its own time.
  struct ReplyBytes : bus::BusObserver {
    bus::EventMask events() const override { return bus::kByteEvents; }
    void on_bytes(bus::Direction dir, std::span<const std::uint8_t> bytes, TimeUs at_us) override {
      if (dir == bus::Direction::ServosToHost) finished.insert(finished.end(), bytes.size(), at_us);
    }
    std::vector<TimeUs> finished;
  } replies;
  Rig r(bus::Timing::Real, 115200);
  r.bus->add_observer(&replies);
  r.write("#0QD\r");
  std::size_t seen = 0;
  while (!r.bus->wire_idle()) {
    const TimeUs wake = r.driver->next_wake_us();
    r.bus->advance_to(wake);
    for (; seen < replies.finished.size(); ++seen) EXPECT_EQ(wake, replies.finished[seen]) << "byte " << seen;
  }
  EXPECT_EQ(seen, 6u);  // *0QD0\r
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
