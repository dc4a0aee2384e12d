// The metrics text of a bus in virtual time: every family has HELP and TYPE
// once, samples follow their family, labels are bus and id, counters match
// the bus's, and a histogram's buckets are cumulative and end in +Inf.
#include "emulator/observe/metrics.hpp"

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;
using namespace lss::observe;

namespace {

/// name{labels} → value, checking the text's grammar line by line.
std::map<std::string, double> parse(const std::string& text) {
  static const std::regex help(R"(# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) .+)");
  static const std::regex type(R"(# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram))");
  static const std::regex sample(
      R"(([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="(\\.|[^"\\])*")(,[a-zA-Z_][a-zA-Z0-9_]*="(\\.|[^"\\])*")*\})? ([-+0-9.eE]+|\+Inf|NaN))");
  std::map<std::string, double> out;
  std::set<std::string> families;
  std::string current;
  std::istringstream in(text);
  std::smatch m;
  for (std::string line; std::getline(in, line);) {
    if (std::regex_match(line, m, help)) {
      EXPECT_TRUE(families.insert(m[1]).second) << "family twice: " << line;
      current = m[1];
    } else if (std::regex_match(line, m, type)) {
      EXPECT_EQ(m[1], current) << line;
    } else if (std::regex_match(line, m, sample)) {
      const std::string name = m[1];
      EXPECT_EQ(name.rfind(current, 0), 0u) << "sample outside its family: " << line;
      out[line.substr(0, line.rfind(' '))] = std::stod(line.substr(line.rfind(' ') + 1));
    } else {
      ADD_FAILURE() << "not the text format: " << line;
    }
  }
  return out;
}

}  // namespace

TEST(Metrics, WireCountersFaultsAndServoGaugesOfABus) {
  bus::BusConfig cfg;
  cfg.servos = {{5, "LSS-ST1", 0}, {6, "LSS-ST1", 0}};
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(2), store, 0);
  const std::string q = "#254QID\r";
  b.host_write(std::span(reinterpret_cast<const std::uint8_t*>(q.data()), q.size()), 1'300'000, 115200);
  bus::FaultSpec heat;
  heat.kind = bus::FaultKind::Heat;
  heat.servo = 6;
  heat.watts = 1.0;
  b.add_fault(heat, 1'300'000);
  b.advance_to(1'400'000);

  RealTimeFigures rt;
  rt.late_buckets = {{10, 3}, {100, 7}};
  rt.late_count = 8;
  rt.late_sum_us = 420;
  rt.resyncs = 1;
  rt.late_ticks = 4;
  const MetricsSource src[] = {{&b, &rt}};
  const auto m = parse(format_metrics(src));
  EXPECT_EQ(m.at(R"(lss_bus_frames_in_total{bus="bus0"})"), 1);
  EXPECT_EQ(m.at(R"(lss_bus_collisions_total{bus="bus0"})"), 1);
  EXPECT_EQ(m.at(R"(lss_bus_replies_out_total{bus="bus0"})"), 2);
  EXPECT_EQ(m.at(R"(lss_bus_faults_active{bus="bus0"})"), 1);
  EXPECT_EQ(m.at(R"(lss_servo_status{bus="bus0",id="5"})"), 1) << "limp after boot";
  EXPECT_EQ(m.at(R"(lss_servo_powered{bus="bus0",id="6"})"), 1);
  EXPECT_EQ(m.at(R"(lss_servo_safe_reason{bus="bus0",id="6"})"), 0);
  EXPECT_GT(m.at(R"(lss_servo_voltage_mv{bus="bus0",id="5"})"), 10000);
  EXPECT_EQ(m.at(R"(lss_reply_byte_lateness_us_bucket{bus="bus0",le="10"})"), 3);
  EXPECT_EQ(m.at(R"(lss_reply_byte_lateness_us_bucket{bus="bus0",le="+Inf"})"), 8);
  EXPECT_EQ(m.at(R"(lss_reply_byte_lateness_us_count{bus="bus0"})"), 8);
  EXPECT_EQ(m.at(R"(lss_physics_resyncs_total{bus="bus0"})"), 1);
  EXPECT_EQ(m.at(R"(lss_physics_late_ticks_total{bus="bus0"})"), 4);
  EXPECT_EQ(m.at(R"(lss_bus_physics_ticks_total{bus="bus0"})"), static_cast<double>(b.counters().physics_ticks));
  EXPECT_GT(b.counters().physics_ticks, 1000u) << "1.4 s of 1 ms periods";
}

TEST(Metrics, LabelValuesAreEscaped) {
  PromText p;
  p.family("x", "gauge", "h");
  p.sample("x", {{"bus", "a\"b\\c\nd"}}, 1.5);
  EXPECT_EQ(p.text(), "# HELP x h\n# TYPE x gauge\nx{bus=\"a\\\"b\\\\c\\nd\"} 1.5\n");
}
