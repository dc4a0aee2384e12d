// The API the dashboard adds, in virtual time over real buses: GET /v1/world
// and /v1/world/poses from a MuJoCo world (inline MJCF) and under the
// kinematic plant, GET /v1/fault-kinds and /v1/schema generated from their
// tables, ?brief=1 servos with the plant's temperatures, POST /v1/console
// putting a line on the host line (its reply comes back) and its 400s.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/control/api.hpp"
#include "emulator/control/bus_target.hpp"
#include "emulator/physics/physics.hpp"
#include "emulator/servo/eeprom.hpp"
#include "protocol/parameter_table.hpp"

namespace lss::control {
namespace {

constexpr TimeUs kMs = 1000;

const char* kArm = R"(<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="upper" pos="0 0 0.1">
      <joint name="lss_1" type="hinge" axis="0 0 1"/>
      <geom name="link" type="box" size="0.05 0.01 0.01" pos="0.05 0 0" rgba="0 1 0 1" mass="0.05"/>
      <body name="hand" pos="0.1 0 0">
        <geom name="tip" type="sphere" size="0.01" mass="0.01"/>
      </body>
    </body>
  </worldbody>
</mujoco>)";

struct Rig {
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::string wire;
  std::unique_ptr<BusTarget> target;
  std::unique_ptr<Api> api;

  explicit Rig(bool mujoco) {
    bus::BusConfig cfg;
    cfg.timing = bus::Timing::Fast;
    cfg.boot_delay_us = 100 * kMs;
    cfg.servos = {{1, "LSS-ST1", 0}};
    std::unique_ptr<physics::Plant> plant;
    if (mujoco) {
      physics::PlantConfig pc;
      pc.mjcf_text = kArm;
      physics::PlantJoint j;
      j.servo_id = 1;
      pc.joints.push_back(j);
      plant = std::make_unique<physics::MujocoPlant>(pc);
    } else {
      plant = std::make_unique<bus::KinematicPlant>(cfg.servos.size());
    }
    bus = std::make_unique<bus::Bus>(cfg, std::move(plant), store, 0);
    bus->set_output_sink([this](std::span<const std::uint8_t> b, TimeUs) { wire.append(b.begin(), b.end()); });
    target = std::make_unique<BusTarget>(*bus);
    api = std::make_unique<Api>(std::vector<ControlTarget*>{target.get()});
    bus->advance_to(200 * kMs);
  }
  ApiResponse get(const std::string& path) { return api->handle("GET", path, ""); }
  ApiResponse post(const std::string& path, const std::string& body) { return api->handle("POST", path, body); }
};

TEST(DashboardApi, WorldOfAMujocoBus) {
  Rig rig(true);
  const ApiResponse r = rig.get("/v1/world");
  ASSERT_EQ(r.status, 200u) << r.body;
  EXPECT_EQ(r.body["physics"], "mujoco");
  ASSERT_EQ(r.body["bodies"].size(), 3u);
  EXPECT_EQ(r.body["bodies"][1]["name"], "upper");
  EXPECT_EQ(r.body["bodies"][2]["name"], "hand");
  EXPECT_EQ(r.body["bodies"][2]["parent"], 1);
  EXPECT_DOUBLE_EQ(r.body["bodies"][2]["pos"][0].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(r.body["bodies"][2]["pos"][2].get<double>(), 0.1);
  ASSERT_EQ(r.body["geoms"].size(), 3u);
  const Json& link = r.body["geoms"][1];
  EXPECT_EQ(link["name"], "link");
  EXPECT_EQ(link["type"], "box");
  EXPECT_EQ(link["body"], 1);
  EXPECT_EQ(link["size"], Json::parse("[0.05, 0.01, 0.01]"));
  EXPECT_EQ(link["rgba"], Json::parse("[0, 1, 0, 1]"));
  EXPECT_EQ(link["pos"], Json::parse("[0.05, 0, 0]"));
  EXPECT_EQ(link["quat"], Json::parse("[1, 0, 0, 0]"));
  EXPECT_EQ(r.body["geoms"][0]["type"], "plane");
  EXPECT_EQ(rig.api->handle("DELETE", "/v1/world", "").status, 405u);
}

TEST(DashboardApi, AMoveOnTheWireTurnsTheBodies) {
  Rig rig(true);
  const Json before = rig.get("/v1/world/poses").body;
  ASSERT_EQ(before["poses"].size(), 3u);
  EXPECT_NEAR(before["poses"][2][0].get<double>(), 0.1, 1e-6);  // the hand on +x
  const std::string move = "#1D900\r";  // 90 degrees
  rig.bus->host_write({reinterpret_cast<const std::uint8_t*>(move.data()), move.size()}, rig.bus->now_us(), 115200);
  rig.bus->advance_to(rig.bus->now_us() + 3000 * kMs);
  const Json after = rig.get("/v1/world/poses").body;
  EXPECT_GT(after["t_us"].get<TimeUs>(), before["t_us"].get<TimeUs>());
  // A quarter turn about z: the hand leaves the x axis for the y axis.
  EXPECT_NEAR(after["poses"][2][0].get<double>(), 0.0, 0.01);
  EXPECT_NEAR(std::abs(after["poses"][2][1].get<double>()), 0.1, 0.01);
}

TEST(DashboardApi, KinematicPhysicsHasNoWorld) {
  Rig rig(false);
  const ApiResponse r = rig.get("/v1/world");
  ASSERT_EQ(r.status, 200u);
  EXPECT_EQ(r.body["physics"], "kinematic");
  EXPECT_EQ(r.body["t_us"], 200 * kMs);
  EXPECT_TRUE(r.body["bodies"].empty());
  EXPECT_TRUE(r.body["geoms"].empty());
  EXPECT_TRUE(rig.get("/v1/world/poses").body["poses"].empty());
}

TEST(DashboardApi, FaultKindsAreTheTable) {
  Rig rig(false);
  const ApiResponse r = rig.get("/v1/fault-kinds");
  ASSERT_EQ(r.status, 200u);
  ASSERT_EQ(r.body.size(), bus::fault_kinds().size());
  for (std::size_t i = 0; i < r.body.size(); ++i) {
    const bus::FaultKindInfo& k = bus::fault_kinds()[i];
    const Json& j = r.body[i];
    EXPECT_EQ(j["kind"], k.name);
    EXPECT_EQ(j["acts_on"], bus::acts_on_name(k.acts_on));
    EXPECT_EQ(j["per_event"], k.per_event);
    ASSERT_EQ(j["params"].size(), k.params.size()) << k.name;
    for (std::size_t p = 0; p < k.params.size(); ++p) {
      const bus::FaultParam& fp = k.params[p];
      const Json& jp = j["params"][p];
      EXPECT_EQ(jp["name"], fp.name);
      EXPECT_EQ(jp["unit"], fp.unit);
      EXPECT_EQ(jp["required"], fp.required);
      EXPECT_EQ(jp["type"], fp.integer ? "integer" : "number");
      const std::uint32_t baud = rig.bus->config().baud;
      const bus::FaultLimits lim = bus::fault_param_limits(fp, baud);
      EXPECT_DOUBLE_EQ(jp["max"].get<double>(), lim.max) << fp.name;
      if (fp.max_is_line_capacity) {
        EXPECT_DOUBLE_EQ(jp["max"].get<double>(), baud / 10);
      }
    }
  }
  const Json* heat = nullptr;
  for (const Json& j : r.body)
    if (j["kind"] == "heat") heat = &j;
  ASSERT_NE(heat, nullptr);
  EXPECT_EQ((*heat)["servo"], "optional");
  EXPECT_EQ((*heat)["params"][0]["unit"], "W");
}

TEST(DashboardApi, SchemaNamesTheNumbers) {
  Rig rig(false);
  const Json s = rig.get("/v1/schema").body;
  ASSERT_EQ(s["statuses"].size(), 11u);
  EXPECT_EQ(s["statuses"][1], Json::parse(R"({"code": 1, "name": "limp"})"));
  EXPECT_EQ(s["statuses"][6]["name"], "holding");
  EXPECT_EQ(s["statuses"][10]["name"], "safe_mode");
  ASSERT_EQ(s["safe_mode_reasons"].size(), 4u);
  EXPECT_EQ(s["safe_mode_reasons"][3]["name"], "temperature");
  ASSERT_EQ(s["led_colors"].size(), 8u);
  EXPECT_EQ(s["led_colors"][1]["rgb"], "#ff0000");
  ASSERT_EQ(s["parameters"].size(), protocol::kParamCount);
  for (std::size_t i = 0; i < protocol::kParamCount; ++i) {
    EXPECT_EQ(s["parameters"][i]["key"], protocol::kParams[i].key);
    EXPECT_EQ(s["parameters"][i]["session"], protocol::kParams[i].session);
    EXPECT_EQ(s["parameters"][i]["eeprom"], protocol::kParams[i].stored);
  }
  EXPECT_EQ(s["modes"], Json::parse(R"(["serial", "rc_position", "rc_wheel"])"));
}

TEST(DashboardApi, BriefServosLeaveOutTheMapsAndCarryThePlantsTemperatures) {
  Rig rig(true);
  const Json full = rig.get("/v1/servos").body;
  const Json brief = rig.get("/v1/servos?brief=1").body;
  ASSERT_EQ(full.size(), 1u);
  ASSERT_EQ(brief.size(), 1u);
  EXPECT_TRUE(full[0].contains("session"));
  EXPECT_FALSE(brief[0].contains("session"));
  EXPECT_FALSE(brief[0].contains("eeprom"));
  for (const char* k : {"id", "model", "status", "position_ddeg", "winding_dc", "case_dc", "blink", "led"})
    EXPECT_EQ(brief[0][k], full[0][k]) << k;
  EXPECT_EQ(brief[0]["case_dc"], brief[0]["temperature_dc"]);
  EXPECT_NEAR(brief[0]["winding_dc"].get<double>(), 250.0, 20.0);  // about the ambient, 25 °C
  EXPECT_EQ(rig.get("/v1/servos?brief=0").body, full);
}

TEST(DashboardApi, ConsolePutsTheLineOnTheHostLine) {
  Rig rig(false);
  const ApiResponse r = rig.post("/v1/console", R"({"line": "#1QD"})");
  ASSERT_EQ(r.status, 200u) << r.body;
  EXPECT_EQ(r.body["bytes"], 5);
  rig.bus->advance_to(rig.bus->now_us() + 20 * kMs);
  EXPECT_EQ(rig.wire.substr(0, 4), "*1QD");
  rig.wire.clear();
  EXPECT_EQ(rig.post("/v1/console", R"({"line": "#1QID\r#1QID\n"})").body["bytes"], 12);  // ends in \n: nothing added

  const std::pair<std::string, std::string> bad[] = {
      {R"({"line": ")" + std::string(257, 'A') + R"("})", "'line': is 257 bytes"},
      {R"({"line": "#1QD\u00e9"})", "not ASCII"},
      {R"({"line": "#1\u0001QD"})", "a control character"},
      {R"({"line": 5})", "must be a string"},
      {R"({"line": ""})", "is empty"},
      {R"({})", "'line': is required"},
      {R"({"line": "#1QD", "echo": true})", "'echo': unknown field"},
  };
  for (const auto& [body, message] : bad) {
    const ApiResponse e = rig.post("/v1/console", body);
    EXPECT_EQ(e.status, 400u) << body;
    EXPECT_NE(e.body["error"].get<std::string>().find(message), std::string::npos) << e.body;
  }
  EXPECT_EQ(rig.post("/v1/console", R"({"line": ")" + std::string(256, 'A') + R"("})").status, 200u);
  EXPECT_EQ(rig.api->handle("GET", "/v1/console", "").status, 405u);
}

}  // namespace
}  // namespace lss::control
