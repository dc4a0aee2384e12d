// Helpers of the physics tests: a plant with warning checks, a reference
// trapezoidal profile (the servo layer owns the real one) and a loop that runs
// control_step + MujocoPlant::step in virtual time.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>

#include "emulator/physics/physics.hpp"
#include "emulator/servo/controller.hpp"

namespace lss::physics::test {

/// Fails the current test if MuJoCo warned, in the plant's mjData or through mju_warning.
class WarningGuard {
 public:
  WarningGuard() : start_(mujoco_warning_count()) { install_mujoco_warning_handler(); }
  ~WarningGuard() {
    EXPECT_EQ(mujoco_warning_count(), start_) << "MuJoCo warned: " << last_mujoco_warning();
  }
  WarningGuard(const WarningGuard&) = delete;
  WarningGuard& operator=(const WarningGuard&) = delete;

 private:
  std::uint64_t start_;
};

/// One generated servo of `model` with a load, at a fixed supply without sag.
inline PlantConfig single_servo(const std::string& model, HornLoad load = {}, std::int32_t supply_mv = 12000) {
  PlantConfig c;
  c.supply_mv = supply_mv;
  c.supply_resistance_ohm = 0.0;
  PlantJoint j;
  j.servo_id = 0;
  j.model = model;
  j.load = load;
  c.joints.push_back(j);
  return c;
}

/// The controller's view of a servo model.
inline servo::ControllerMotor motor_of(const ServoModel& m) {
  return servo::ControllerMotor{m.r25_ohm, m.ke_v_s_rad, m.duty_limit};
}

/// A reference trapezoid (or triangle) from start to target: vmax rad/s, accel rad/s².
struct Trapezoid {
  double start_rad = 0.0;
  double target_rad = 0.0;
  double vmax_rad_s = 1.0;
  double accel_rad_s2 = 10.0;

  double duration_s() const {
    const double d = std::abs(target_rad - start_rad);
    const double t_acc = vmax_rad_s / accel_rad_s2;
    if (d < vmax_rad_s * t_acc) return 2.0 * std::sqrt(d / accel_rad_s2);
    return d / vmax_rad_s + t_acc;
  }
  /// Position and velocity of the reference at t seconds after the start.
  void at(double t, double& pos, double& vel) const {
    const double d = std::abs(target_rad - start_rad);
    const double sign = target_rad >= start_rad ? 1.0 : -1.0;
    const double v = std::min(vmax_rad_s, std::sqrt(d * accel_rad_s2));
    const double t_acc = v / accel_rad_s2;
    const double total = duration_s();
    double s = 0.0, sv = 0.0;
    if (t <= 0.0) {
    } else if (t < t_acc) {
      s = 0.5 * accel_rad_s2 * t * t;
      sv = accel_rad_s2 * t;
    } else if (t < total - t_acc) {
      s = 0.5 * accel_rad_s2 * t_acc * t_acc + v * (t - t_acc);
      sv = v;
    } else if (t < total) {
      const double r = total - t;
      s = d - 0.5 * accel_rad_s2 * r * r;
      sv = accel_rad_s2 * r;
    } else {
      s = d;
    }
    pos = start_rad + sign * s;
    vel = sign * sv;
  }
};

/// Runs `steps` periods of control_step + step on slot 0; `input` may change the
/// input each period (t = seconds since the start), `each` sees every reading.
inline void run_closed_loop(MujocoPlant& plant, std::size_t steps,
                            const std::function<servo::ControlInput(double t)>& input,
                            const std::function<void(double t, const JointReading&)>& each = {},
                            std::size_t joint = 0) {
  servo::ControllerState state;
  const servo::ControllerMotor motor = motor_of(plant.servo_model(joint));
  const double period_s = static_cast<double>(plant.period_us()) * 1e-6;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * period_s;
    const servo::ControlInput in = input(t);
    plant.command(joint, servo::control_step(in, plant.reading(joint), motor, period_s, state));
    plant.step();
    if (each) each(t + period_s, plant.reading(joint));
  }
}

/// Open-loop: the same duty every period for `seconds`.
inline void run_open_loop(MujocoPlant& plant, double duty, double seconds, std::size_t joint = 0) {
  DriveCommand cmd;
  cmd.bridge_enabled = true;
  cmd.duty = duty;
  const auto steps = static_cast<std::size_t>(std::lround(seconds * 1e6 / static_cast<double>(plant.period_us())));
  for (std::size_t k = 0; k < steps; ++k) {
    plant.command(joint, cmd);
    plant.step();
  }
}

/// Steady-state no-load speed of the motor model at a supply voltage and full duty.
inline double analytic_no_load_speed(const ServoModel& m, double volts) {
  const double k = m.kt_nm_a() / m.r25_ohm;
  return (k * m.duty_limit * volts - m.coulomb_friction_nm) / (k * m.ke_v_s_rad + m.viscous_friction_nm_s_rad);
}

}  // namespace lss::physics::test
