// The trace recorder on a bus in virtual time: a header, then one row per servo
// per sample at the rate asked, each on disk as soon as the writer is flushed.
#include "emulator/observe/trace.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;
using namespace lss::observe;

namespace {

/// The rows the trace took before its formatting moved to the writer: each
/// servo's row formatted on the bus's thread at every sample time (10 ms grid).
struct FormatNow final : bus::BusObserver {
  explicit FormatNow(bus::Bus& b) : bus(b) { bus.add_observer(this); }
  ~FormatNow() override { bus.remove_observer(this); }
  bus::EventMask events() const override { return bus::kPhysicsEvents; }
  void on_physics(const bus::PhysicsEvent& e) override {
    if (e.at_us % 10'000 != 0) return;
    for (std::size_t slot = 0; slot < bus.servo_count(); ++slot) rows.push_back(to_csv_row(sample_servo(bus, slot, e.at_us)));
  }
  bus::Bus& bus;
  std::vector<std::string> rows;
};

std::string temp_csv() {
  std::random_device rd;
  return (std::filesystem::temp_directory_path() / ("lss-trace-" + std::to_string(::getpid()) + "-" + std::to_string(rd()) + ".csv"))
      .string();
}

void send(bus::Bus& b, const std::string& s, TimeUs at) {
  b.host_write(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), at, 115200);
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST(TraceRecorder, OneRowPerServoPerSampleAtTheRate) {
  std::random_device rd;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("lss-trace-" + std::to_string(::getpid()) + "-" + std::to_string(rd()) + ".csv"))
          .string();
  bus::BusConfig cfg;
  cfg.servos = {{1, "LSS-ST1", 0}, {2, "LSS-ST1", 0}};
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(2), store, 0);
  {
    auto writer = AsyncLineWriter::open(path);
    writer->push(trace_csv_header());
    TraceRecorder trace(b, writer, 100.0);
    const std::string move = "#2D900\r";
    b.host_write(std::span(reinterpret_cast<const std::uint8_t*>(move.data()), move.size()), 1'300'000, 115200);
    b.advance_to(1'999'999);
    trace.flush();
    const auto lines = lines_of(path);
    ASSERT_EQ(lines.size(), 1u + 2u * 200u) << "header + 200 samples (0 .. 1.99 s) x 2 servos";
    EXPECT_EQ(lines[0], trace_csv_header());
    EXPECT_EQ(lines[1].substr(0, 11), "0,bus0,1,0,");
    EXPECT_EQ(lines[2].substr(0, 11), "0,bus0,2,0,");
    EXPECT_EQ(lines[3].substr(0, 15), "10000,bus0,1,0,");
    // Servo 2 moves to 90.0° after 1.3 s: its target shows, then its position reaches it.
    const std::string& last = lines.back();
    EXPECT_EQ(last.substr(0, 15), "1990000,bus0,2,") << last;
    std::vector<std::string> cells;
    std::stringstream ss(last);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), trace_columns().size());
    EXPECT_EQ(cells[5], "900") << "target_ddeg";
    EXPECT_EQ(cells[4], "900") << "position_ddeg";
    EXPECT_EQ(trace.samples(), 200u);
    EXPECT_EQ(trace.dropped(), 0u);
  }
  std::filesystem::remove(path);
}

TEST(TraceRecorder, ARateThatIsNotPositiveIsRefused) {
  bus::BusConfig cfg;
  cfg.servos = {{1, "LSS-ST1", 0}};
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(1), store, 0);
  EXPECT_THROW(TraceRecorder(b, AsyncLineWriter::open("/dev/null"), 0.0), std::invalid_argument);
}

TEST(TraceRecorder, RowsFormattedOnTheWriterAreTheRowsOfTheBusAtEachSample) {
  const std::string path = temp_csv();
  bus::BusConfig cfg;
  cfg.servos = {{1, "LSS-ST1", 0}, {2, "LSS-ST1", 0}, {3, "LSS-HS1", 0}};
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(3), store, 0);
  {
    auto writer = AsyncLineWriter::open(path);
    TraceRecorder trace(b, writer, 100.0);
    FormatNow now(b);  // after the trace: sees each period in the same state
    send(b, "#1D-450\r#3WD300\r", 1'300'000);
    send(b, "#2D900T400\r", 1'500'000);
    b.advance_to(2'499'999);
    trace.flush();
    EXPECT_EQ(trace.samples(), 250u);
    EXPECT_EQ(lines_of(path), now.rows) << "byte for byte what formatting on the bus's thread gave";
  }
  std::filesystem::remove(path);
}

TEST(TraceRecorder, AStalledOutputDropsWholeSamplesAndCountsThem) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  // Fill the pipe so the writer's first write blocks: nothing drains until we read.
  ASSERT_EQ(::fcntl(fds[1], F_SETFL, O_NONBLOCK), 0);
  std::string fill(4096, 'f');
  fill.back() = '\n';
  std::size_t filled = 0;
  for (ssize_t n; (n = ::write(fds[1], fill.data(), fill.size())) > 0;) filled += static_cast<std::size_t>(n);
  ASSERT_EQ(::fcntl(fds[1], F_SETFL, 0), 0);
  bus::BusConfig cfg;
  cfg.servos = {{1, "LSS-ST1", 0}, {2, "LSS-ST1", 0}};
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(2), store, 0);
  std::string got;
  std::thread reader;
  std::uint64_t samples = 0, dropped = 0;
  {
    auto writer = std::make_shared<AsyncLineWriter>(fds[1], true, "pipe", 2048);
    TraceRecorder trace(b, writer, 100.0);
    b.advance_to(999'999);  // 100 samples of ~2 x 40 bytes: far more than 2 KiB
    samples = trace.samples();
    dropped = trace.dropped();
    EXPECT_EQ(samples, 100u);
    EXPECT_GT(dropped, 0u);
    EXPECT_LT(dropped, samples);
    reader = std::thread([&] {
      char buf[65536];
      for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) got.append(buf, static_cast<std::size_t>(n));
    });
    trace.flush();
    EXPECT_EQ(writer->written(), 2 * (samples - dropped));
  }  // the writer closes the pipe: the reader sees its end
  reader.join();
  ::close(fds[0]);
  ASSERT_GE(got.size(), filled);
  std::vector<std::string> rows;
  std::stringstream ss(got.substr(filled));
  for (std::string l; std::getline(ss, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 2 * (samples - dropped)) << "whole samples, none torn";
  for (std::size_t i = 0; i < rows.size(); i += 2) {
    EXPECT_EQ(rows[i].substr(0, rows[i].find(',')), rows[i + 1].substr(0, rows[i + 1].find(','))) << "one time per sample";
    EXPECT_NE(rows[i].find(",bus0,1,"), std::string::npos) << rows[i];
    EXPECT_NE(rows[i + 1].find(",bus0,2,"), std::string::npos) << rows[i + 1];
  }
}
