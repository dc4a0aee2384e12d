// A plant without dynamics, for protocol transcripts: a joint whose bridge is
// enabled with hold_reference sits exactly on the firmware's reference, so
// positions in transcripts are exact. Sensors read nominal idle figures.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "emulator/physics/plant.hpp"

namespace lss::bus {

/// The nominal readings of the kinematic plant: the one table of its physical
/// assumptions. Provenance: these are not measurements. They are round,
/// plausible figures for an LSS-ST1 at rest on a 3S LiPo (11.1 V nominal,
/// the supply the Lynxmotion kits use; idle electronics draw of tens of mA;
/// 25.0 °C room), chosen so transcripts have fixed, readable values.
struct KinematicPlantParams {
  TimeUs period_us = 1000;           ///< physics period (the bus default, 1 ms)
  std::int32_t supply_mv = 11100;    ///< supply voltage reported at every connector (no sag)
  std::int32_t ambient_dc = 250;     ///< ambient and servo temperature, 0.1 °C
  double idle_current_a = 0.060;     ///< electronics draw of a powered servo at rest
  double driven_motor_current_a = 0.0;  ///< motor current with the bridge enabled (no load, no friction)
  double blocked_motor_current_a = 1.500;  ///< motor current while the bridge drives a blocked joint
  double no_load_speed_rad_s = 6.3;  ///< speed at duty 1 when not following the reference (~60 rpm)
};

/// Plant of N joints that follow DriveCommand references exactly.
class KinematicPlant final : public physics::Plant {
 public:
  explicit KinematicPlant(std::size_t joints, KinematicPlantParams params = {});

  std::size_t joint_count() const override;
  TimeUs period_us() const override;
  void command(std::size_t joint, const physics::DriveCommand& cmd) override;
  void step() override;
  const physics::JointReading& reading(std::size_t joint) const override;
  void set_powered(std::size_t joint, bool powered) override;
  void set_supply_mv(std::int32_t supply_mv) override;
  void set_ambient_dc(std::int32_t ambient_dc) override;
  void set_external_torque_mnm(std::size_t joint, double torque_mnm) override;
  void set_blocked(std::size_t joint, bool blocked) override;
  void set_extra_heat_w(std::size_t joint, double watts) override;

  /// Test hook: puts a joint at a position (e.g. a horn moved by hand).
  void set_position_rad(std::size_t joint, double position_rad);
  /// What the plant was last told (for tests).
  double external_torque_mnm(std::size_t joint) const;
  double extra_heat_w(std::size_t joint) const;
  bool blocked(std::size_t joint) const;
  bool powered(std::size_t joint) const;

 private:
  struct Joint {
    physics::DriveCommand cmd{};
    physics::JointReading reading{};
    bool powered = false;
    bool blocked = false;
    double torque_mnm = 0.0;
    double heat_w = 0.0;
  };
  void refresh_sensors(Joint& j) const;

  KinematicPlantParams params_;
  std::vector<Joint> joints_;
};

}  // namespace lss::bus
