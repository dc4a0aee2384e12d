// The servo firmware's control law (see controller.hpp and models/README.md
// "Control law"): profile → duty with AS/AH-dependent gains, a wheel speed loop,
// EM0 full speed, RDM open loop, the CHD holding deadband, limp, the MMD cap and
// the current-limit window (CGM). No clock.
#include "emulator/servo/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace lss::servo {
namespace {

/// Below this bus voltage the duty does not matter; avoids dividing by ~0.
constexpr double kMinUsefulVoltage_v = 0.5;

constexpr std::int32_t kMinStiffness = -10, kMaxStiffness = 10;

/// The gain factor of every stiffness step and its square root, worked out
/// once: a holding servo's period looks them up instead of calling exp2 and
/// sqrt. The values are libm's own (exp2 of a run-time argument, as the law
/// computed it every period before), so every duty is bit-identical.
struct StiffnessTable {
  double factor[kMaxStiffness - kMinStiffness + 1];
  double sqrt_factor[kMaxStiffness - kMinStiffness + 1];
};

const StiffnessTable& stiffness_table() {
  static const StiffnessTable table = [] {
    StiffnessTable t{};
    for (std::int32_t s = kMinStiffness; s <= kMaxStiffness; ++s) {
      volatile double half = static_cast<double>(s) / 2.0;  // volatile: libm's exp2, never the compiler's
      t.factor[s - kMinStiffness] = std::exp2(half);
      t.sqrt_factor[s - kMinStiffness] = std::sqrt(t.factor[s - kMinStiffness]);
    }
    return t;
  }();
  return table;
}

std::size_t stiffness_index(std::int32_t s) {
  return static_cast<std::size_t>(std::clamp(s, kMinStiffness, kMaxStiffness) - kMinStiffness);
}

}  // namespace

double stiffness_gain_factor(std::int32_t stiffness) { return stiffness_table().factor[stiffness_index(stiffness)]; }

physics::DriveCommand control_step(const ControlInput& in, const physics::JointReading& sensors,
                                   const ControllerMotor& motor, double period_s, ControllerState& state) {
  static const ControllerGains kDefaultGains{};
  return control_step(in, sensors, motor, period_s, state, kDefaultGains);
}

void limp_step(ControllerState& state) {
  if (state.last_mode != DriveMode::Limp) {
    state.integral = 0.0;
    state.last_mode = DriveMode::Limp;
  }
  state.last_error = 0.0;
}

physics::DriveCommand control_step(const ControlInput& in, const physics::JointReading& sensors,
                                   const ControllerMotor& motor, double period_s, ControllerState& state,
                                   const ControllerGains& gains) {
  physics::DriveCommand cmd;
  cmd.ref_position_rad = in.ref_position_rad;
  cmd.ref_velocity_rad_s = in.ref_velocity_rad_s;
  if (in.mode == DriveMode::Limp) {
    limp_step(state);
    return cmd;  // bridge open, duty 0
  }
  if (in.mode != state.last_mode) {
    state.integral = 0.0;
    state.last_mode = in.mode;
  }

  const double v_bus = std::max(sensors.bus_voltage_v, kMinUsefulVoltage_v);
  const double omega = sensors.velocity_rad_s;
  // Duty that balances the back-EMF at a speed: the model-based feed-forward.
  const double ff_per_rad_s = motor.ke_v_s_rad / v_bus;

  double duty = 0.0;
  switch (in.mode) {
    case DriveMode::Position: {
      const std::size_t step = stiffness_index(in.moving ? in.angular_stiffness : in.holding_stiffness);
      const double factor = stiffness_table().factor[step];
      const double kp = (in.moving ? gains.kp_move_per_rad : gains.kp_hold_per_rad) * factor;
      // Damping grows with the square root of the stiffness: the damping ratio stays put.
      const double kd = gains.kd_per_rad_s * stiffness_table().sqrt_factor[step];
      const double p_ref = in.moving ? in.ref_position_rad : in.target_position_rad;
      const double v_ref = in.moving ? in.ref_velocity_rad_s : 0.0;
      double error = p_ref - sensors.position_rad;
      // CHD: while holding, no correction within the deadband; beyond it the
      // correction starts from the deadband's edge (no step in duty).
      const double band = in.moving ? 0.0 : std::max(in.holding_deadband_rad, 0.0);
      error = std::fabs(error) <= band ? 0.0 : error - std::copysign(band, error);
      duty = kp * error + kd * (v_ref - omega) + ff_per_rad_s * v_ref;
      state.last_error = error;
      cmd.hold_reference = true;
      if (!in.moving) {
        cmd.ref_position_rad = in.target_position_rad;
        cmd.ref_velocity_rad_s = 0.0;
      }
      break;
    }
    case DriveMode::FullSpeed: {
      const std::size_t step = stiffness_index(in.holding_stiffness);
      const double factor = stiffness_table().factor[step];
      const double kp = std::max(gains.kp_full_speed_per_rad, gains.kp_hold_per_rad * factor);
      const double error = in.target_position_rad - sensors.position_rad;
      duty = kp * error - gains.kd_per_rad_s * stiffness_table().sqrt_factor[step] * omega;
      state.last_error = error;
      cmd.hold_reference = true;
      cmd.ref_position_rad = in.target_position_rad;
      cmd.ref_velocity_rad_s = 0.0;
      break;
    }
    case DriveMode::Wheel: {
      const double error = in.wheel_velocity_rad_s - omega;
      state.integral = std::clamp(state.integral + gains.ki_wheel_per_rad * error * period_s,
                                  -gains.wheel_integral_limit, gains.wheel_integral_limit);
      duty = ff_per_rad_s * in.wheel_velocity_rad_s + gains.kp_wheel_per_rad_s * error + state.integral;
      state.last_error = error;
      cmd.ref_velocity_rad_s = in.wheel_velocity_rad_s;
      break;
    }
    case DriveMode::OpenLoop:
      duty = in.open_loop_duty;
      state.last_error = 0.0;
      // The speed the motor model gives for this duty with no load (the kinematic plant follows it).
      cmd.ref_velocity_rad_s = motor.ke_v_s_rad > 0.0 ? in.open_loop_duty * v_bus / motor.ke_v_s_rad : 0.0;
      cmd.ref_position_rad = sensors.position_rad;
      break;
    case DriveMode::Limp:
      break;
  }

  // MMD caps the duty (1023 = the hardware's own limit).
  const double mmd = std::clamp(static_cast<double>(in.max_motor_duty), 0.0, 1023.0) / 1023.0;
  const double u_max = std::clamp(motor.duty_limit, 0.0, 1.0) * mmd;
  duty = std::clamp(duty, -u_max, u_max);

  // Current limit: I = (u·V − Ke·ω)/R, so |I| ≤ I_lim ⇔ u ∈ [(Ke·ω − R·I_lim)/V, (Ke·ω + R·I_lim)/V].
  if (in.current_limit_a) {
    const double i_lim = std::max(*in.current_limit_a, 0.0);
    const double emf = motor.ke_v_s_rad * omega;
    const double lo = (emf - motor.resistance_ohm * i_lim) / v_bus;
    const double hi = (emf + motor.resistance_ohm * i_lim) / v_bus;
    const double a = std::max(lo, -u_max);
    const double b = std::min(hi, u_max);
    if (a <= b) {
      duty = std::clamp(duty, a, b);
    } else {
      // The back-EMF puts the whole window outside ±u_max: the nearest reachable
      // duty is the one that keeps the current smallest.
      duty = lo > u_max ? u_max : -u_max;
    }
  }

  if (!std::isfinite(duty)) duty = 0.0;  // bad sensor input never reaches the bridge
  cmd.bridge_enabled = true;
  cmd.duty = duty;
  return cmd;
}

}  // namespace lss::servo
