// How one bus of the Options becomes a running bus::Bus: its configuration,
// its plant and the environment it starts in. The daemon builds its buses
// with these, and `lss-emu replay` rebuilds the same buses from a record's
// options, so a replayed bus is the recorded one, bit for bit.
#pragma once

#include <memory>

#include "emulator/bus/bus.hpp"
#include "emulator/setup/options.hpp"
#include "emulator/physics/physics.hpp"
#include "emulator/physics/plant.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::daemon {

/// The bus configuration of `bo` (serials filled in: given, else derived).
bus::BusConfig bus_config(const Options& opts, const BusOptions& bo);

/// What the MuJoCo plant of `bo` is built from (its servos, loads, supply, user
/// model file); --write-mjcf generates its MJCF from the same.
physics::PlantConfig plant_config(const BusOptions& bo);

/// The plant of `bo`: kinematic, or MuJoCo stepped on a worker thread in
/// lockstep with the bus (results identical to stepping inline). `mjcf_text`,
/// when not empty, is the user's MJCF given as text instead of bo.mjcf's file.
/// Throws std::exception on a bad model.
std::unique_ptr<physics::Plant> make_plant(const Options& opts, const BusOptions& bo, const std::string& mjcf_text = {});

/// The bus at virtual time 0 with its starting environment, on `store`.
std::unique_ptr<bus::Bus> make_bus(const Options& opts, const BusOptions& bo, std::unique_ptr<physics::Plant> plant,
                                   servo::EepromStore& store);

}  // namespace lss::daemon
