// The control law (emulator/servo/controller.cpp): limp, AS/AH gain mapping,
// MMD cap, the current-limit window, wheel speed loop, EM0, and profile tracking
// on the MuJoCo plant.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

using servo::control_step;
using servo::ControlInput;
using servo::ControllerMotor;
using servo::ControllerState;
using servo::DriveMode;

const ControllerMotor kMotor{3.0, 1.15, 0.97};

JointReading at_rest(double position_rad = 0.0, double volts = 12.0) {
  JointReading r;
  r.position_rad = position_rad;
  r.bus_voltage_v = volts;
  return r;
}

ControlInput hold(double target_rad, std::int32_t ah = 4) {
  ControlInput in;
  in.mode = DriveMode::Position;
  in.target_position_rad = target_rad;
  in.holding_stiffness = ah;
  return in;
}

TEST(ControlLaw, LimpOpensTheBridge) {
  ControllerState st;
  ControlInput in = hold(1.0);
  in.mode = DriveMode::Limp;
  const DriveCommand cmd = control_step(in, at_rest(), kMotor, 0.001, st);
  EXPECT_FALSE(cmd.bridge_enabled);
  EXPECT_EQ(cmd.duty, 0.0);
}

TEST(ControlLaw, ALimpStepResetsTheStateAsALimpControlStepDoes) {
  // Wheel mode winds up an integral; a limp period (either way) clears it and the last error.
  ControllerState a, b;
  ControlInput wheel;
  wheel.mode = DriveMode::Wheel;
  wheel.wheel_velocity_rad_s = 3.0;
  for (int i = 0; i < 50; ++i) {
    control_step(wheel, at_rest(), kMotor, 0.001, a);
    control_step(wheel, at_rest(), kMotor, 0.001, b);
  }
  ASSERT_NE(a.integral, 0.0);
  ControlInput limp;
  limp.mode = DriveMode::Limp;
  control_step(limp, at_rest(), kMotor, 0.001, a);
  servo::limp_step(b);
  for (const ControllerState* s : {&a, &b}) {
    EXPECT_EQ(s->integral, 0.0);
    EXPECT_EQ(s->last_error, 0.0);
    EXPECT_EQ(s->last_mode, DriveMode::Limp);
  }
  // Back to wheel mode, both restart from the same state.
  EXPECT_EQ(control_step(wheel, at_rest(), kMotor, 0.001, a).duty, control_step(wheel, at_rest(), kMotor, 0.001, b).duty);
}

TEST(ControlLaw, StiffnessDoublesEveryTwoSteps) {
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(0), 1.0);
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(2), 2.0);
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(4), 4.0);
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(-4), 0.25);
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(99), 32.0) << "clamped to +10";
  EXPECT_DOUBLE_EQ(servo::stiffness_gain_factor(-99), 1.0 / 32.0) << "clamped to -10";
}

TEST(ControlLaw, StiffnessFactorsAreLibmsExp2BitForBit) {
  // The law looks the factors up; they must be what exp2 gave when it was called every period.
  for (std::int32_t s = -10; s <= 10; ++s) {
    volatile double half = s / 2.0;
    EXPECT_EQ(servo::stiffness_gain_factor(s), std::exp2(half)) << "AH/AS " << s;
  }
}

TEST(ControlLaw, HoldingDutyGrowsWithAH) {
  double last = 0.0;
  for (std::int32_t ah = -10; ah <= 10; ++ah) {
    ControllerState st;
    const double duty = control_step(hold(0.001, ah), at_rest(), kMotor, 0.001, st).duty;
    EXPECT_GT(duty, last) << "AH " << ah;
    last = duty;
  }
}

TEST(ControlLaw, MovingUsesASAndHoldingUsesAH) {
  ControlInput in = hold(0.01, 4);
  in.ref_position_rad = 0.01;
  in.angular_stiffness = -4;
  ControllerState st;
  const double holding = control_step(in, at_rest(), kMotor, 0.001, st).duty;
  in.moving = true;
  const double moving = control_step(in, at_rest(), kMotor, 0.001, st).duty;
  EXPECT_LT(moving, holding);
  in.angular_stiffness = 4;
  EXPECT_GT(control_step(in, at_rest(), kMotor, 0.001, st).duty, moving);
}

TEST(ControlLaw, MmdCapsTheDuty) {
  ControllerState st;
  ControlInput in = hold(3.0);
  EXPECT_DOUBLE_EQ(control_step(in, at_rest(), kMotor, 0.001, st).duty, 0.97);
  in.max_motor_duty = 512;
  EXPECT_NEAR(control_step(in, at_rest(), kMotor, 0.001, st).duty, 0.97 * 512.0 / 1023.0, 1e-12);
  in.target_position_rad = -3.0;
  EXPECT_NEAR(control_step(in, at_rest(), kMotor, 0.001, st).duty, -0.97 * 512.0 / 1023.0, 1e-12);
  in.max_motor_duty = 0;
  EXPECT_EQ(control_step(in, at_rest(), kMotor, 0.001, st).duty, 0.0);
  in.max_motor_duty = 5000;  // out of range: the hardware limit still holds
  EXPECT_DOUBLE_EQ(std::abs(control_step(in, at_rest(), kMotor, 0.001, st).duty), 0.97);
}

TEST(ControlLaw, CurrentLimitWindowFollowsTheBackEmf) {
  ControllerState st;
  ControlInput in = hold(3.0);
  in.current_limit_a = 1.0;
  // At rest: |u| ≤ R·I/V = 0.25.
  EXPECT_NEAR(control_step(in, at_rest(), kMotor, 0.001, st).duty, 0.25, 1e-12);
  // Turning at 5 rad/s: u ∈ [(5.75 − 3)/12, (5.75 + 3)/12].
  JointReading moving = at_rest();
  moving.velocity_rad_s = 5.0;
  EXPECT_NEAR(control_step(in, moving, kMotor, 0.001, st).duty, 8.75 / 12.0, 1e-12);
  in.target_position_rad = -3.0;
  EXPECT_NEAR(control_step(in, moving, kMotor, 0.001, st).duty, 2.75 / 12.0, 1e-12) << "braking is limited too";
  // A back-EMF beyond the duty range: the nearest duty that minimises the current.
  moving.velocity_rad_s = 20.0;
  EXPECT_DOUBLE_EQ(control_step(in, moving, kMotor, 0.001, st).duty, 0.97);
}

TEST(ControlLaw, BadSensorsNeverReachTheBridge) {
  ControllerState st;
  JointReading bad = at_rest();
  bad.position_rad = std::nan("");
  bad.bus_voltage_v = 0.0;
  const DriveCommand cmd = control_step(hold(1.0), bad, kMotor, 0.001, st);
  EXPECT_TRUE(std::isfinite(cmd.duty));
  EXPECT_LE(std::abs(cmd.duty), 0.97);
}

TEST(ControlLaw, FullSpeedDrivesAtFullDutyUntilNearTheTarget) {
  ControllerState st;
  ControlInput in;
  in.mode = DriveMode::FullSpeed;
  in.target_position_rad = 1.0;
  EXPECT_DOUBLE_EQ(control_step(in, at_rest(), kMotor, 0.001, st).duty, 0.97);
  EXPECT_DOUBLE_EQ(control_step(in, at_rest(0.9), kMotor, 0.001, st).duty, 0.97);
  EXPECT_LT(std::abs(control_step(in, at_rest(1.0), kMotor, 0.001, st).duty), 1e-12);
}

// ---------------------------------------------------------------- closed loop on the plant

TEST(ClosedLoop, CurrentLimitHoldsOnAStall) {
  test::WarningGuard guard;
  MujocoPlant plant(test::single_servo("LSS-ST1", {.gravity = false}));
  plant.set_blocked(0, true);
  double peak = 0.0;
  test::run_closed_loop(
      plant, 1000,
      [](double) {
        ControlInput in = hold(2.0);
        in.current_limit_a = 1.2;
        return in;
      },
      [&](double, const JointReading& r) { peak = std::max(peak, std::abs(r.motor_current_a)); });
  EXPECT_LE(peak, 1.2 + 1e-9);
  EXPECT_GT(peak, 1.1);
}

TEST(ClosedLoop, WheelModeReachesItsSpeedEitherWay) {
  test::WarningGuard guard;
  for (const double speed : {3.0, -5.0, 0.5}) {
    MujocoPlant plant(test::single_servo("LSS-ST1", {.inertia_kg_m2 = 0.002, .gravity = false}));
    test::run_closed_loop(plant, 2000, [speed](double) {
      ControlInput in;
      in.mode = DriveMode::Wheel;
      in.wheel_velocity_rad_s = speed;
      return in;
    });
    EXPECT_NEAR(plant.reading(0).velocity_rad_s, speed, 0.03 * std::abs(speed) + 0.02) << speed;
  }
}

TEST(ClosedLoop, WheelModeHoldsSpeedAgainstGravityLoad) {
  test::WarningGuard guard;
  MujocoPlant plant(test::single_servo("LSS-ST1", {.mass_kg = 0.2, .arm_m = 0.1, .gravity = true}));
  double min_v = 1e9, max_v = -1e9;
  test::run_closed_loop(
      plant, 6000,
      [](double) {
        ControlInput in;
        in.mode = DriveMode::Wheel;
        in.wheel_velocity_rad_s = 2.0;
        return in;
      },
      [&](double t, const JointReading& r) {
        if (t > 2.0) {
          min_v = std::min(min_v, r.velocity_rad_s);
          max_v = std::max(max_v, r.velocity_rad_s);
        }
      });
  EXPECT_GT(min_v, 1.0);
  EXPECT_LT(max_v, 3.0);
}

// The stiffest and the softest settings settle on the lightest and on a heavy load
// (AH −10 is a very soft spring: the arm sags far under gravity).
TEST(ClosedLoop, ExtremeStiffnessIsStable) {
  test::WarningGuard guard;
  for (const double inertia : {0.0, 0.02}) {
    for (const std::int32_t ah : {-10, 10}) {
      MujocoPlant plant(test::single_servo("LSS-HS1", {.inertia_kg_m2 = inertia, .mass_kg = 0.1, .arm_m = 0.1}));
      double late_max_speed = 0.0;
      test::run_closed_loop(
          plant, 8000, [ah](double) { return hold(0.3, ah); },
          [&](double t, const JointReading& r) {
            if (t > 7.5) late_max_speed = std::max(late_max_speed, std::abs(r.velocity_rad_s));
          });
      EXPECT_LT(late_max_speed, 0.01) << "AH " << ah << " inertia " << inertia;
      EXPECT_NEAR(plant.reading(0).position_rad, 0.3, ah > 0 ? 0.005 : 1.0) << "AH " << ah;
    }
  }
}

struct MoveCase {
  const char* model;
  double distance_rad;
  double vmax_rad_s;
  double accel_rad_s2;
  HornLoad load;
};

class ProfileTracking : public ::testing::TestWithParam<MoveCase> {};

TEST_P(ProfileTracking, PeakSpeedMatchesTheProfileAndSettles) {
  test::WarningGuard guard;
  const MoveCase& mc = GetParam();
  MujocoPlant plant(test::single_servo(mc.model, mc.load));
  const test::Trapezoid profile{0.0, mc.distance_rad, mc.vmax_rad_s, mc.accel_rad_s2};
  double peak = 0.0;
  const double end_s = profile.duration_s();
  const auto steps = static_cast<std::size_t>((end_s + 1.0) * 1000.0);
  test::run_closed_loop(
      plant, steps,
      [&](double t) {
        ControlInput in;
        in.mode = DriveMode::Position;
        in.moving = t < end_s;
        in.target_position_rad = profile.target_rad;
        profile.at(t, in.ref_position_rad, in.ref_velocity_rad_s);
        return in;
      },
      [&](double, const JointReading& r) { peak = std::max(peak, std::abs(r.velocity_rad_s)); });
  EXPECT_NEAR(peak, mc.vmax_rad_s, 0.10 * mc.vmax_rad_s) << mc.model;
  EXPECT_NEAR(plant.reading(0).position_rad, mc.distance_rad, 0.0087) << "within 0.5° after 1 s of holding";
  EXPECT_EQ(plant.warning_count(), 0);
}

INSTANTIATE_TEST_SUITE_P(
    Moves, ProfileTracking,
    ::testing::Values(MoveCase{"LSS-ST1", 3.1416, 3.1416, 17.45, {.gravity = false}},  // 180° at 180 °/s, AA 100
                      MoveCase{"LSS-ST1", -1.5708, 1.0, 10.0, {.mass_kg = 0.1, .arm_m = 0.1}},
                      MoveCase{"LSS-HS1", 6.0, 4.0, 20.0, {.inertia_kg_m2 = 0.002, .gravity = false}},
                      MoveCase{"LSS-HT1", 2.0, 2.5, 15.0, {.mass_kg = 0.3, .arm_m = 0.1}}));

}  // namespace
}  // namespace lss::physics
