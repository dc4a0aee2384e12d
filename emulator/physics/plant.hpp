// The plant a bus of servos drives: one joint per servo. The firmware (servo layer)
// decides a drive command each physics period; the plant turns it into motion,
// current, voltage and temperature. Implementations: the MuJoCo world (physics.hpp)
// and the kinematic plant (kinematic_plant.hpp, for protocol transcripts).
#pragma once

#include <cstddef>
#include <cstdint>

#include "emulator/physics/world.hpp"
#include "emulator/time.hpp"

namespace lss::physics {

/// What the firmware asks of its H-bridge and motor during the next period.
struct DriveCommand {
  bool bridge_enabled = false;       ///< false: bridge open, the motor is limp (no torque)
  double duty = 0.0;                 ///< signed fraction of the bus voltage applied, −1..1
  double ref_position_rad = 0.0;     ///< profile reference, output shaft, factory frame
  double ref_velocity_rad_s = 0.0;   ///< profile reference velocity
  bool hold_reference = false;       ///< kinematic plant only: follow ref exactly when bridge is enabled
};

/// What the servo's sensors read after a period.
struct JointReading {
  double position_rad = 0.0;        ///< output shaft, continuous (multi-turn), factory frame
  double velocity_rad_s = 0.0;
  double motor_current_a = 0.0;     ///< signed winding current
  double supply_current_a = 0.0;    ///< drawn from the supply, incl. electronics idle current (QC)
  double bus_voltage_v = 0.0;       ///< at the servo's connector, after supply sag (QV)
  double winding_temp_c = 25.0;     ///< fast thermal node
  double case_temp_c = 25.0;        ///< slow thermal node (QT)
  double duty_applied = 0.0;        ///< duty after the plant's own limits
};

/// The world a bus drives. One instance per bus; index i is the servo's slot on the bus.
class Plant {
 public:
  virtual ~Plant() = default;

  virtual std::size_t joint_count() const = 0;
  /// Fixed physics period.
  virtual TimeUs period_us() const = 0;

  /// Sets the command applied during the following step(s).
  virtual void command(std::size_t joint, const DriveCommand& cmd) = 0;
  /// Advances the world by one period.
  virtual void step() = 0;
  /// Sensors of one joint after the last step.
  virtual const JointReading& reading(std::size_t joint) const = 0;
  /// The plant to make this period's reading() and command() calls on, valid
  /// until the next step(): this one, or for a wrapper that steps elsewhere
  /// (ThreadedPlant) the wrapped plant once its step is done. The bus's
  /// control loop calls it once a period instead of every call checking.
  virtual Plant& settled() { return *this; }

  /// Power: an unpowered servo draws nothing and its bridge is open.
  virtual void set_powered(std::size_t joint, bool powered) = 0;

  // Environment and physical faults (the control API and scenarios drive these).
  virtual void set_supply_mv(std::int32_t supply_mv) = 0;
  virtual void set_ambient_dc(std::int32_t ambient_dc) = 0;
  virtual void set_external_torque_mnm(std::size_t joint, double torque_mnm) = 0;
  virtual void set_blocked(std::size_t joint, bool blocked) = 0;
  virtual void set_extra_heat_w(std::size_t joint, double watts) = 0;

  // The world as the dashboard draws it (GET /v1/world).
  /// Bodies and geoms, fixed at construction (safe to read at any time), or
  /// nullptr for a plant without a world (the kinematic plant).
  virtual const WorldGeometry* world() const { return nullptr; }
  /// Every body's pose after the last step. Call it where reading() may be
  /// called (a ThreadedPlant waits for the step in flight first).
  virtual void body_poses(BodyPoses& out) const {
    out.t_us = 0;
    out.poses.clear();
  }
};

}  // namespace lss::physics
