// A whole bus on a MuJoCo plant stepped by ThreadedPlant (as the daemon runs it)
// answers exactly as the same bus on the plant stepped inline: the same reply
// bytes at the same virtual times, through moves, a blocked joint, a supply
// change, power cycles and faults. Virtual time only.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/physics/physics.hpp"
#include "emulator/physics/threaded_plant.hpp"
#include "emulator/servo/eeprom.hpp"

using namespace lss;

namespace {

struct Out {
  std::string bytes;
  std::vector<TimeUs> at;
};

physics::PlantConfig plant_config(const bus::BusConfig& cfg) {
  physics::PlantConfig pc;
  pc.supply_mv = cfg.supply_mv;
  pc.ambient_dc = cfg.ambient_dc;
  for (const auto& s : cfg.servos) {
    physics::PlantJoint j;
    j.servo_id = s.factory_id;
    j.model = s.model;
    j.load = {.mass_kg = 0.1, .arm_m = 0.05, .gravity = true};
    pc.joints.push_back(j);
  }
  return pc;
}

/// Runs one scripted session and returns what the host received.
Out run_session(bool threaded) {
  bus::BusConfig cfg;
  for (std::uint8_t id = 0; id < 6; ++id) cfg.servos.push_back({id, id % 2 ? "LSS-HS1" : "LSS-ST1", 0});
  std::unique_ptr<physics::Plant> plant = std::make_unique<physics::MujocoPlant>(plant_config(cfg));
  if (threaded) plant = std::make_unique<physics::ThreadedPlant>(std::move(plant));
  servo::MemoryEepromStore store;
  bus::Bus bus(cfg, std::move(plant), store, 0);
  Out out;
  bus.set_output_sink([&](std::span<const std::uint8_t> b, TimeUs at) {
    out.bytes.append(b.begin(), b.end());
    out.at.insert(out.at.end(), b.size(), at);
  });
  auto send = [&](const std::string& s, TimeUs at) {
    bus.advance_to(at);
    bus.host_write(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), at, 115200);
  };
  TimeUs t = 1'400'000;  // after the boot silence
  send("#0D900#1D-450#2WD300#3D1800S200\r", t);
  for (int i = 0; i < 40; ++i) {
    t += 25'000;
    send("#" + std::to_string(i % 6) + "QD\r#" + std::to_string(i % 6) + "QC\r", t);
    if (i == 10) {
      bus::FaultSpec block;
      block.kind = bus::FaultKind::Block;
      block.servo = 1;
      bus.add_fault(block, t);
    }
    if (i == 15) bus.set_supply_mv(7000, t);
    if (i == 20) bus.power(4, bus::PowerAction::Cycle, t);
    if (i == 25) bus.set_external_torque_mnm(5, 150.0, t);
    if (i == 30) send("#254QV\r#2Q\r#1Q\r#3QT\r", t + 5'000);
  }
  bus.advance_to(t + 200'000);
  return out;
}

TEST(ThreadedBus, RepliesAreIdenticalToTheInlinePlant) {
  const Out inline_out = run_session(false);
  const Out threaded_out = run_session(true);
  EXPECT_EQ(threaded_out.bytes, inline_out.bytes);
  EXPECT_EQ(threaded_out.at, inline_out.at);
  // The session exercised physics: servo 1's reported position moved by more than 10 degrees.
  std::vector<int> qd1;
  for (auto p = inline_out.bytes.find("*1QD"); p != std::string::npos; p = inline_out.bytes.find("*1QD", p + 1))
    qd1.push_back(std::stoi(inline_out.bytes.substr(p + 4)));
  ASSERT_GE(qd1.size(), 5u);
  EXPECT_GT(*std::max_element(qd1.begin(), qd1.end()) - *std::min_element(qd1.begin(), qd1.end()), 100);
  EXPECT_GT(inline_out.bytes.size(), 500u);
}

}  // namespace
