// Options → bus::Bus (see bus_setup.hpp): one place for the daemon and replay.
#include "emulator/setup/bus_setup.hpp"

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/physics/physics.hpp"
#include "emulator/physics/servo_model.hpp"
#include "emulator/physics/threaded_plant.hpp"

namespace lss::daemon {

bus::BusConfig bus_config(const Options& opts, const BusOptions& bo) {
  bus::BusConfig bc;
  bc.name = bo.name;
  bc.baud = bo.baud;
  bc.timing = opts.timing;
  bc.boot_delay_us = static_cast<TimeUs>(opts.boot_delay_s * 1e6 + 0.5);
  bc.seed = opts.seed;
  for (std::size_t slot = 0; slot < bo.servos.size(); ++slot) {
    const auto& so = bo.servos[slot];
    bus::ServoSlotConfig sc;
    sc.factory_id = so.id;
    sc.model = so.model;
    sc.serial = so.serial.value_or(bus::derive_serial(bo.name, slot));
    bc.servos.push_back(sc);
  }
  return bc;
}

physics::PlantConfig plant_config(const BusOptions& bo) {
  physics::PlantConfig pc;
  pc.supply_mv = bo.supply_mv;
  pc.ambient_dc = bo.ambient_dc;
  pc.mjcf_path = bo.mjcf;
  for (const auto& so : bo.servos) {
    physics::PlantJoint j;
    j.servo_id = so.id;
    j.model = so.model;
    j.joint_name = so.joint;
    const LoadOptions& l = *so.load;
    j.load.inertia_kg_m2 = l.inertia_kg_m2;
    j.load.mass_kg = l.mass_kg;
    j.load.arm_m = l.arm_m;
    j.load.friction_nm = l.friction_nm;
    j.load.gravity = l.gravity;
    pc.joints.push_back(j);
  }
  return pc;
}

std::unique_ptr<physics::Plant> make_plant(const Options& opts, const BusOptions& bo, const std::string& mjcf_text) {
  if (opts.physics == PhysicsKind::Kinematic) {
    bus::KinematicPlantParams p;
    p.supply_mv = bo.supply_mv;
    p.ambient_dc = bo.ambient_dc;
    return std::make_unique<bus::KinematicPlant>(bo.servos.size(), p);
  }
  physics::install_mujoco_warning_handler();
  physics::PlantConfig pc = plant_config(bo);
  pc.mjcf_text = mjcf_text;
  // MuJoCo steps on a worker thread in lockstep with the bus (threaded_plant.hpp): the I/O thread
  // keeps the wire's pace while a large bus steps; results are identical to stepping inline.
  return std::make_unique<physics::ThreadedPlant>(std::make_unique<physics::MujocoPlant>(pc));
}

std::unique_ptr<bus::Bus> make_bus(const Options& opts, const BusOptions& bo, std::unique_ptr<physics::Plant> plant,
                                   servo::EepromStore& store) {
  auto b = std::make_unique<bus::Bus>(bus_config(opts, bo), std::move(plant), store, 0);
  b->set_supply_mv(bo.supply_mv, 0);
  b->set_ambient_dc(bo.ambient_dc, 0);
  return b;
}

}  // namespace lss::daemon
