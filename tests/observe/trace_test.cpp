// The trace recorder on a bus in virtual time: a header, then one row per servo
// per sample at the rate asked, each on disk as soon as the writer is flushed.
#include "emulator/observe/trace.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;
using namespace lss::observe;

namespace {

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
