// The servo firmware's control law: from the motion profile's reference and the
// sensors to a drive command for the H-bridge, once per physics period.
// Pure functions of their inputs and a small state; no clock.
#pragma once

#include <cstdint>
#include <optional>

#include "emulator/physics/plant.hpp"

namespace lss::servo {

/// What the firmware wants of the motor this period.
enum class DriveMode : std::uint8_t {
  Limp,      ///< bridge open (L, safe mode, boot, unpowered)
  Position,  ///< follow ref_position/ref_velocity (moving, AS gains) or hold target (AH gains)
  Wheel,     ///< speed loop on wheel_velocity_rad_s
  FullSpeed, ///< EM0: drive at full duty towards target, hold there
  OpenLoop,  ///< RDM: a fixed duty, no feedback
};

struct ControlInput {
  DriveMode mode = DriveMode::Limp;
  bool moving = false;                 ///< true while a profile runs (AS gains), false when holding (AH)
  double ref_position_rad = 0.0;       ///< profile reference, factory frame
  double ref_velocity_rad_s = 0.0;
  double target_position_rad = 0.0;    ///< final target of the move (hold point)
  double wheel_velocity_rad_s = 0.0;
  std::int32_t angular_stiffness = 0;  ///< AS, −10..10
  std::int32_t holding_stiffness = 4;  ///< AH, −10..10
  std::int32_t max_motor_duty = 1023;  ///< MMD, 0..1023 caps |duty|
  double holding_deadband_rad = 0.0;   ///< CHD: holding, an error within this gets no correction
  double open_loop_duty = 0.0;         ///< OpenLoop: the duty, −1..1 (factory direction)
  std::optional<double> current_limit_a;  ///< keep |I| at or below this (protection / CH / CL)
};

/// Per-servo memory of the controller (integrators, filters).
struct ControllerState {
  double integral = 0.0;      ///< wheel mode: integral of the speed error, in duty
  double last_error = 0.0;    ///< last position or speed error (diagnostics)
  DriveMode last_mode = DriveMode::Limp;  ///< the integral restarts when the mode changes
};

/// Motor constants the controller needs (from the model's data table).
struct ControllerMotor {
  double resistance_ohm = 3.0;
  double ke_v_s_rad = 1.15;
  double duty_limit = 0.97;
};

/// Gains of the control law, in duty per unit of error. The defaults are the
/// documented choice (models/README.md "Control law"); tests may override them.
struct ControllerGains {
  double kp_move_per_rad = 10.0;       ///< position gain while moving at AS 0
  double kp_hold_per_rad = 2.5;       ///< holding gain at AH 0 (AH 4 default → 10 /rad)
  double kd_per_rad_s = 0.1;         ///< velocity-error damping at stiffness 0
  double kp_full_speed_per_rad = 60.0;  ///< EM0: saturates until about 1° from the target
  double kp_wheel_per_rad_s = 0.15;   ///< wheel speed loop, proportional
  double ki_wheel_per_rad = 2.0;      ///< wheel speed loop, integral (duty per rad of accumulated error)
  double wheel_integral_limit = 0.3;  ///< anti-windup bound of the wheel integral, duty
};

/// Stiffness step (AS or AH, −10..10) → gain multiplier: doubles every two steps.
double stiffness_gain_factor(std::int32_t stiffness);

/// One period of the control law; period_s is the physics period.
physics::DriveCommand control_step(const ControlInput& in, const physics::JointReading& sensors,
                                   const ControllerMotor& motor, double period_s, ControllerState& state);

/// A period with the bridge open (DriveMode::Limp): what control_step does to
/// the state for one, without a ControlInput (the limp servos of an idle bus).
void limp_step(ControllerState& state);

/// The same with explicit gains.
physics::DriveCommand control_step(const ControlInput& in, const physics::JointReading& sensors,
                                   const ControllerMotor& motor, double period_s, ControllerState& state,
                                   const ControllerGains& gains);

}  // namespace lss::servo
