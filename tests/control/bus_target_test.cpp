// The control plane over a real Bus with the KinematicPlant, in virtual time:
// the API's view of servos, faults reaching the wire (a dropped reply), power
// cycles and scenarios applied through BusTarget. No clock, no sleep.
#include <gtest/gtest.h>

#include <string>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/control/api.hpp"
#include "emulator/control/bus_target.hpp"
#include "emulator/control/scenario.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::control {
namespace {

constexpr TimeUs kMs = 1000;

struct RealBus : ::testing::Test {
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::string wire;  ///< every byte the host received
  std::unique_ptr<BusTarget> target;
  std::unique_ptr<Api> api;
  int changes = 0;

  void SetUp() override {
    bus::BusConfig cfg;
    cfg.timing = bus::Timing::Fast;
    cfg.boot_delay_us = 100 * kMs;
    cfg.servos = {{1, "LSS-ST1", 0}, {2, "LSS-ST1", 0}};
    bus = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, 0);
    bus->set_output_sink([this](std::span<const std::uint8_t> bytes, TimeUs) { wire.append(bytes.begin(), bytes.end()); });
    target = std::make_unique<BusTarget>(*bus, nullptr, [this] { ++changes; });
    api = std::make_unique<Api>(std::vector<ControlTarget*>{target.get()});
    run_to(200 * kMs);  // past the boot silence
  }
  void run_to(TimeUs t) { bus->advance_to(t); }
  /// Sends a line at the bus's present time and runs 20 ms; returns what came back.
  std::string ask(const std::string& line) {
    wire.clear();
    TimeUs t = bus->now_us();
    bus->host_write({reinterpret_cast<const std::uint8_t*>(line.data()), line.size()}, t, 115200);
    run_to(t + 20 * kMs);
    return wire;
  }
};

TEST_F(RealBus, KindNamesAgreeWithTheEngine) {
  for (const auto& k : bus::fault_kinds()) EXPECT_EQ(k.name, bus::fault_kind_name(k.kind));
  EXPECT_EQ(bus::fault_kinds().size(), bus::all_fault_kinds().size());
}

TEST_F(RealBus, ServosAsTheApiSeesThem) {
  auto r = api->handle("GET", "/v1/servos", "");
  ASSERT_EQ(r.status, 200u);
  ASSERT_EQ(r.body.size(), 2u);
  EXPECT_EQ(r.body[0]["id"], 1);
  EXPECT_EQ(r.body[1]["id"], 2);
  EXPECT_EQ(r.body[0]["powered"], true);
  EXPECT_EQ(r.body[0]["power_state"], "serial");
  EXPECT_TRUE(r.body[0]["eeprom"].is_object());
  ask("#1LED4\r");
  EXPECT_EQ(api->handle("GET", "/v1/servos/1", "").body["led"], 4);
}

TEST_F(RealBus, DropReplyFaultSilencesOneServoUntilRemoved) {
  EXPECT_EQ(ask("#1QID\r"), "*1QID1\r");
  auto add = api->handle("POST", "/v1/faults", R"({"kind":"drop_reply","servo":1})");
  ASSERT_EQ(add.status, 201u) << add.body;
  EXPECT_EQ(add.body["id"], "f1");
  EXPECT_GT(changes, 0);
  EXPECT_EQ(ask("#1QID\r"), "");
  EXPECT_EQ(ask("#2QID\r"), "*2QID2\r");
  EXPECT_EQ(api->handle("GET", "/v1/bus", "").body["counters"]["replies_dropped"], 1);
  EXPECT_EQ(api->handle("DELETE", "/v1/faults/f1", "").status, 200u);
  EXPECT_EQ(ask("#1QID\r"), "*1QID1\r");
}

TEST_F(RealBus, EngineRefusalsBecome400NamingTheField) {
  auto r = api->handle("POST", "/v1/faults", R"({"kind":"noise","bytes_per_s":100000})");
  EXPECT_EQ(r.status, 400u) << r.body;
  EXPECT_NE(r.body["error"].get<std::string>().find("bytes_per_s"), std::string::npos) << r.body;
}

TEST_F(RealBus, PowerCycleBringsTheBootSilenceAndLosesTheSession) {
  ask("#1LED4\r");
  ASSERT_EQ(ask("#1QLED\r"), "*1QLED4\r");
  auto r = api->handle("POST", "/v1/servos/1/power", R"({"action":"cycle"})");
  ASSERT_EQ(r.status, 200u);
  EXPECT_EQ(ask("#1QLED\r"), "");  // within the 100 ms boot silence
  run_to(bus->now_us() + 150 * kMs);
  EXPECT_EQ(ask("#1QLED\r"), "*1QLED0\r");
}

TEST_F(RealBus, ModeReadsBackInTheWordsItIsWrittenIn) {
  EXPECT_EQ(api->handle("GET", "/v1/servos/1", "").body["mode"], "serial");
  for (const char* mode : {"rc_wheel", "rc_position", "serial"}) {
    auto r = api->handle("POST", "/v1/servos/1/mode", std::string(R"({"mode":")") + mode + "\"}");
    ASSERT_EQ(r.status, 200u) << r.body;
    api->handle("POST", "/v1/servos/1/power", R"({"action":"cycle"})");
    run_to(bus->now_us() + 150 * kMs);  // past the boot
    r = api->handle("GET", "/v1/servos/1", "");
    EXPECT_EQ(r.body["mode"], mode) << r.body;
    EXPECT_EQ(r.body["power_state"], std::string(mode) == "serial" ? "serial" : "rc") << r.body;
  }
}

TEST_F(RealBus, EnvironmentReachesTheBus) {
  auto r = api->handle("PUT", "/v1/environment", R"({"supply_mv":7400})");
  ASSERT_EQ(r.status, 200u);
  EXPECT_EQ(bus->environment().supply_mv, 7400);
  EXPECT_EQ(r.body["supply_mv"], 7400);
}

TEST_F(RealBus, ScenarioInVirtualTime) {
  const std::vector<ScenarioBusInfo> infos = {{"bus0", {1, 2}, 115200}};
  Scenario s = Scenario::parse(
      "[[event]]\nat_ms = 300\naction = \"fault\"\nkind = \"drop_reply\"\nservo = 2\nname = \"d\"\n"
      "[[event]]\nat_ms = 500\naction = \"remove_fault\"\nfault = \"d\"\n",
      "s.toml", infos);
  auto step = [&](TimeUs t) {
    while (s.next_due_us() <= t) {
      run_to(s.next_due_us());
      s.apply_due(bus->now_us(), *target);
    }
    run_to(t);
  };
  step(250 * kMs);
  EXPECT_EQ(ask("#2QID\r"), "*2QID2\r");
  step(350 * kMs);
  EXPECT_EQ(bus->faults().size(), 1u);
  EXPECT_EQ(ask("#2QID\r"), "");
  step(550 * kMs);
  EXPECT_TRUE(bus->faults().empty());
  EXPECT_EQ(ask("#2QID\r"), "*2QID2\r");
}

}  // namespace
}  // namespace lss::control
