// Fidelity of MujocoPlant against the reference table (models/README.md): no-load
// speed, stall torque and current, torque per current, idle and load current,
// supply sag, the two thermal time constants, blocked joints, gravity, power.
// Virtual time only; every test fails on any MuJoCo warning.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

using test::analytic_no_load_speed;
using test::run_open_loop;
using test::single_servo;

const ServoModel& model(const std::string& name) { return ServoModelTable::builtin().get(name); }

class ModelFidelity : public ::testing::TestWithParam<std::string> {
 protected:
  test::WarningGuard guard_;
  void TearDown() override {}
};

TEST_P(ModelFidelity, NoLoadSpeedAt12VAnd6V) {
  const ServoModel& m = model(GetParam());
  for (const std::int32_t mv : {12000, 6000}) {
    MujocoPlant plant(single_servo(GetParam(), {.gravity = false}, mv));
    run_open_loop(plant, 1.0, 1.5);
    const double speed = plant.reading(0).velocity_rad_s;
    const double expected = mv == 12000 ? m.ref_no_load_speed_12v_rad_s
                                        : analytic_no_load_speed(m, mv / 1000.0);
    EXPECT_NEAR(speed, expected, 0.10 * expected) << GetParam() << " at " << mv << " mV";
    // Reversing gives the same speed the other way.
    run_open_loop(plant, -1.0, 1.5);
    EXPECT_NEAR(plant.reading(0).velocity_rad_s, -expected, 0.10 * expected);
    EXPECT_EQ(plant.warning_count(), 0);
  }
}

TEST_P(ModelFidelity, StallTorqueAndCurrentInTheFirst200ms) {
  const ServoModel& m = model(GetParam());
  MujocoPlant plant(single_servo(GetParam(), {.gravity = false}));
  plant.set_blocked(0, true);
  double max_torque = 0.0, max_current = 0.0, min_current = 1e9;
  DriveCommand cmd{.bridge_enabled = true, .duty = 1.0};
  for (int k = 0; k < 200; ++k) {
    plant.command(0, cmd);
    plant.step();
    max_torque = std::max(max_torque, plant.motor_torque_nm(0));
    max_current = std::max(max_current, plant.reading(0).motor_current_a);
    min_current = std::min(min_current, plant.reading(0).motor_current_a);
  }
  EXPECT_NEAR(max_torque, m.ref_stall_torque_12v_nm, 0.15 * m.ref_stall_torque_12v_nm);
  EXPECT_NEAR(max_current, m.ref_stall_current_12v_a, 0.10 * m.ref_stall_current_12v_a);
  EXPECT_NEAR(min_current, m.ref_stall_current_12v_a, 0.10 * m.ref_stall_current_12v_a);
  EXPECT_LT(std::abs(plant.reading(0).position_rad), 1e-4) << "a blocked joint moved";
}

// The torque the joint actually delivers: an external torque just below stall is
// overcome, one just above it back-drives the servo.
TEST_P(ModelFidelity, StallTorqueBalancesAnExternalTorque) {
  const ServoModel& m = model(GetParam());
  for (const double factor : {0.85, 1.15}) {
    MujocoPlant plant(single_servo(GetParam(), {.gravity = false}));
    plant.set_external_torque_mnm(0, -factor * m.ref_stall_torque_12v_nm * 1000.0);
    run_open_loop(plant, 1.0, 0.2);
    if (factor < 1.0) {
      EXPECT_GT(plant.reading(0).velocity_rad_s, 0.05) << GetParam() << " stalled below its stall torque";
    } else {
      EXPECT_LT(plant.reading(0).velocity_rad_s, -0.05) << GetParam() << " held above its stall torque";
    }
  }
}

// Δτ_external / ΔI at full duty while turning against a range of loads.
TEST_P(ModelFidelity, TorquePerCurrentSlope) {
  const ServoModel& m = model(GetParam());
  std::vector<double> torque, current;
  for (const double load_fraction : {0.0, 0.15, 0.3, 0.45, 0.6}) {
    MujocoPlant plant(single_servo(GetParam(), {.gravity = false}));
    const double load_nm = load_fraction * m.ref_stall_torque_12v_nm;
    plant.set_external_torque_mnm(0, -load_nm * 1000.0);
    run_open_loop(plant, 1.0, 1.0);
    ASSERT_GT(plant.reading(0).velocity_rad_s, 0.5);
    torque.push_back(load_nm);
    current.push_back(plant.reading(0).motor_current_a);
  }
  const double n = static_cast<double>(torque.size());
  const double mi = std::accumulate(current.begin(), current.end(), 0.0) / n;
  const double mt = std::accumulate(torque.begin(), torque.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < torque.size(); ++i) {
    sxy += (current[i] - mi) * (torque[i] - mt);
    sxx += (current[i] - mi) * (current[i] - mi);
  }
  const double slope = sxy / sxx;
  EXPECT_NEAR(slope, m.kt_nm_a(), 0.05 * m.kt_nm_a()) << GetParam();
  if (GetParam() == "LSS-HT1") {
    EXPECT_NEAR(slope, 0.6, 0.03) << "vendor staff: 0.6 N·m/A";
  }
}

TEST_P(ModelFidelity, BlockedAtFullDutyDoesNotMoveAndDrawsStallCurrent) {
  const ServoModel& m = model(GetParam());
  MujocoPlant plant(single_servo(GetParam(), {.mass_kg = 0.1, .arm_m = 0.1, .gravity = true}));
  run_open_loop(plant, 0.0, 0.05);
  plant.set_blocked(0, true);
  const double p0 = plant.reading(0).position_rad;
  run_open_loop(plant, 1.0, 0.1);
  EXPECT_NEAR(plant.reading(0).motor_current_a, m.ref_stall_current_12v_a, 0.10 * m.ref_stall_current_12v_a);
  run_open_loop(plant, 1.0, 1.0);
  EXPECT_LT(std::abs(plant.reading(0).position_rad - p0), 1e-3);
  EXPECT_LT(std::abs(plant.reading(0).velocity_rad_s), 1e-3);
  // Supply side: |u·I| + I_q.
  EXPECT_NEAR(plant.reading(0).supply_current_a,
              m.duty_limit * plant.reading(0).motor_current_a + m.idle_current_a, 1e-9);
  // Unblocked it moves again.
  plant.set_blocked(0, false);
  run_open_loop(plant, 1.0, 0.3);
  EXPECT_GT(plant.reading(0).position_rad - p0, 0.5);
}

TEST_P(ModelFidelity, IdleSupplyCurrent) {
  MujocoPlant plant(single_servo(GetParam(), {.gravity = false}));
  // Bridge open (limp) and holding still at rest both draw the electronics' 70 mA.
  run_open_loop(plant, 0.0, 0.2);
  EXPECT_NEAR(plant.reading(0).supply_current_a, 0.070, 0.010);
  test::run_closed_loop(plant, 500, [](double) {
    servo::ControlInput in;
    in.mode = servo::DriveMode::Position;
    in.target_position_rad = 0.0;
    return in;
  });
  EXPECT_NEAR(plant.reading(0).supply_current_a, 0.070, 0.010);
}

INSTANTIATE_TEST_SUITE_P(Models, ModelFidelity, ::testing::Values("LSS-ST1", "LSS-HS1", "LSS-HT1"),
                         [](const auto& info) {
                           std::string s = info.param;
                           s.erase(std::remove(s.begin(), s.end(), '-'), s.end());
                           return s;
                         });

/// Holds the arm horizontal (0 rad) for 2 s; returns the supply current at the end.
double holding_supply_current(double mass_kg, bool gravity) {
  MujocoPlant plant(single_servo("LSS-ST1", {.mass_kg = mass_kg, .arm_m = 0.1, .gravity = gravity}));
  test::run_closed_loop(plant, 2000, [](double) {
    servo::ControlInput in;
    in.mode = servo::DriveMode::Position;
    in.target_position_rad = 0.0;
    return in;
  });
  EXPECT_EQ(plant.warning_count(), 0);
  EXPECT_LT(std::abs(plant.reading(0).velocity_rad_s), 0.01);
  return plant.reading(0).supply_current_a;
}

TEST(PlantLoad, GravityOnTheArmRaisesTheHoldingCurrent) {
  test::WarningGuard guard;
  const double without = holding_supply_current(0.2, false);
  const double with = holding_supply_current(0.2, true);
  EXPECT_NEAR(without, 0.070, 0.010);
  // 0.2 kg at 10 cm: 0.196 N·m = 0.43 A in the winding at a duty of I·R/V ≈ 0.11;
  // the supply sees the duty times the winding current.
  const double i_motor = 0.2 * 9.81 * 0.1 / ServoModelTable::builtin().get("LSS-ST1").kt_nm_a();
  const double expected = i_motor * (i_motor * 3.0 / 12.0) + 0.070;
  EXPECT_NEAR(with, expected, 0.2 * (expected - 0.070) + 0.003);
  EXPECT_GT(with, without + 0.03);
}

TEST(PlantLoad, SupplyCurrentRisesWithLoad) {
  test::WarningGuard guard;
  double last = 0.0;
  for (const double mass : {0.0, 0.1, 0.2, 0.4}) {
    const double current = holding_supply_current(mass, true);
    EXPECT_GT(current, last) << mass << " kg";
    last = current;
  }
}

TEST(PlantSupply, VoltageSagsWithTheBusCurrent) {
  test::WarningGuard guard;
  PlantConfig c = single_servo("LSS-ST1", {.gravity = false});
  c.supply_resistance_ohm = 0.5;
  c.joints.push_back(c.joints[0]);
  c.joints[1].servo_id = 1;
  MujocoPlant plant(c);
  run_open_loop(plant, 0.0, 0.01, 0);
  const double idle_v = plant.reading(0).bus_voltage_v;
  EXPECT_NEAR(idle_v, 12.0 - 0.5 * 2 * 0.070, 1e-6);
  plant.set_blocked(1, true);
  run_open_loop(plant, 1.0, 0.05, 1);  // servo 1 stalls; servo 0 keeps its last (idle) command
  const JointReading& r0 = plant.reading(0);
  const JointReading& r1 = plant.reading(1);
  // Both see the same sagged bus: V = V_supply − R·(I_bus0 + I_bus1) of the previous step.
  EXPECT_NEAR(r0.bus_voltage_v, r1.bus_voltage_v, 1e-12);
  EXPECT_NEAR(r1.bus_voltage_v, 12.0 - 0.5 * (r0.supply_current_a + r1.supply_current_a), 0.02);
  EXPECT_LT(r1.bus_voltage_v, 11.0);
  plant.set_supply_mv(7400);
  run_open_loop(plant, 0.0, 0.01, 1);
  EXPECT_NEAR(plant.reading(0).bus_voltage_v, 7.4 - 0.5 * 2 * 0.070, 1e-6);
}

TEST(PlantPower, UnpoweredServoDrawsNothingAndIsLimp) {
  test::WarningGuard guard;
  MujocoPlant plant(single_servo("LSS-ST1", {.gravity = false}));
  plant.set_powered(0, false);
  run_open_loop(plant, 1.0, 0.2);
  EXPECT_EQ(plant.reading(0).supply_current_a, 0.0);
  EXPECT_EQ(plant.reading(0).motor_current_a, 0.0);
  EXPECT_EQ(plant.reading(0).duty_applied, 0.0);
  EXPECT_LT(std::abs(plant.reading(0).position_rad), 1e-9);
  plant.set_powered(0, true);
  run_open_loop(plant, 1.0, 0.2);
  EXPECT_GT(plant.reading(0).position_rad, 0.3);
}

TEST(PlantPower, ExternalTorqueBackDrivesALimpServo) {
  test::WarningGuard guard;
  MujocoPlant plant(single_servo("LSS-ST1", {.gravity = false}));
  DriveCommand limp;
  plant.command(0, limp);
  plant.set_external_torque_mnm(0, 10.0);  // below Coulomb friction (23 mN·m): MuJoCo's soft friction creeps only
  for (int k = 0; k < 500; ++k) plant.step();
  EXPECT_LT(std::abs(plant.reading(0).position_rad), 5e-3);
  plant.set_external_torque_mnm(0, 100.0);
  for (int k = 0; k < 500; ++k) plant.step();
  EXPECT_GT(plant.reading(0).position_rad, 0.1);
  EXPECT_EQ(plant.reading(0).motor_current_a, 0.0) << "an open bridge carries no current";
}

// Constant copper loss: the winding follows within seconds (τ ≈ R_wc·C_w = 9 s),
// the case within many minutes (τ ≈ R_ca·C_c = 9.3 min); steady state P·R.
TEST(PlantThermal, TwoTimeConstantRise) {
  test::WarningGuard guard;
  PlantConfig c = single_servo("LSS-ST1", {.gravity = false});
  c.period_us = 10'000;  // thermal time scales: a coarser period keeps the test quick
  MujocoPlant plant(c);
  const ServoModel& m = plant.servo_model(0);
  plant.set_blocked(0, true);
  const double duty = 0.15;  // ~0.6 A stall: ~1 W of copper loss
  auto power = [&] { const JointReading& r = plant.reading(0); return r.motor_current_a * r.motor_current_a *
                                                                      m.resistance_ohm(r.winding_temp_c); };
  run_open_loop(plant, duty, 45.0);  // 5 winding time constants
  const JointReading early = plant.reading(0);
  const double p_early = power();
  EXPECT_NEAR(early.winding_temp_c - early.case_temp_c, p_early * m.r_wc_k_w, 0.10 * p_early * m.r_wc_k_w);
  const double case_final_rise = p_early * m.r_ca_k_w;
  EXPECT_LT(early.case_temp_c - 25.0, 0.15 * case_final_rise) << "case must lag far behind the winding";
  EXPECT_GT(early.case_temp_c - 25.0, 0.02 * case_final_rise);

  run_open_loop(plant, duty, 3600.0 - 45.0);  // > 6 case time constants
  const JointReading late = plant.reading(0);
  const double p_late = power();
  EXPECT_NEAR(late.case_temp_c - 25.0, p_late * m.r_ca_k_w, 0.05 * p_late * m.r_ca_k_w);
  EXPECT_NEAR(late.winding_temp_c - 25.0, p_late * (m.r_wc_k_w + m.r_ca_k_w),
              0.05 * p_late * (m.r_wc_k_w + m.r_ca_k_w));
  // The hot winding's resistance rose: less current for the same duty.
  EXPECT_LT(late.motor_current_a, early.motor_current_a);
  EXPECT_NEAR(early.motor_current_a / late.motor_current_a,
              m.resistance_ohm(late.winding_temp_c) / m.resistance_ohm(early.winding_temp_c), 1e-3);
}

TEST(PlantThermal, ExtraHeatWarmsTheCaseAndAmbientIsTheFloor) {
  test::WarningGuard guard;
  PlantConfig c = single_servo("LSS-ST1", {.gravity = false});
  c.period_us = 10'000;
  c.ambient_dc = 400;
  MujocoPlant plant(c);
  run_open_loop(plant, 0.0, 60.0);
  EXPECT_NEAR(plant.reading(0).case_temp_c, 40.0, 1e-9);
  plant.set_extra_heat_w(0, 5.0);
  run_open_loop(plant, 0.0, 3600.0);
  EXPECT_NEAR(plant.reading(0).case_temp_c, 40.0 + 5.0 * plant.servo_model(0).r_ca_k_w, 2.0);
  EXPECT_GT(plant.reading(0).case_temp_c, 85.0) << "5 W is enough to trip the 85 °C limit";
  plant.set_ambient_dc(250);
  plant.set_extra_heat_w(0, 0.0);
  run_open_loop(plant, 0.0, 7200.0);
  EXPECT_LT(plant.reading(0).case_temp_c, 26.0);
}

TEST(PlantBus, ManyServosStepTogetherWithoutWarnings) {
  test::WarningGuard guard;
  PlantConfig c;
  for (int id = 0; id < 251; ++id) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(id);
    j.model = id % 3 == 0 ? "LSS-ST1" : id % 3 == 1 ? "LSS-HS1" : "LSS-HT1";
    j.load = {.inertia_kg_m2 = 1e-4 * (id % 5), .mass_kg = 0.02 * (id % 4), .arm_m = 0.05, .gravity = id % 2 == 0};
    c.joints.push_back(j);
  }
  MujocoPlant plant(c);
  ASSERT_EQ(plant.joint_count(), 251u);
  EXPECT_EQ(plant.joint_name(250), "lss_250");
  for (int k = 0; k < 200; ++k) {
    for (std::size_t i = 0; i < plant.joint_count(); ++i) {
      plant.command(i, DriveCommand{.bridge_enabled = true, .duty = (i % 2 ? 0.5 : -0.5)});
    }
    plant.step();
  }
  EXPECT_EQ(plant.warning_count(), 0);
  EXPECT_GT(plant.reading(1).position_rad, 0.1);
  EXPECT_LT(plant.reading(2).position_rad, -0.1);
  EXPECT_NEAR(plant.time_s(), 0.2, 1e-9);
}

TEST(PlantBus, EachServoOfAMixedBusHasItsOwnModelsMotorAndThermalConstants) {
  // Blocked joints at full duty, no supply sag: each servo's current and heating
  // are its model's alone, whatever its neighbours are (the plant keeps one row
  // of constants per model and each slot must point at its own).
  test::WarningGuard guard;
  const std::vector<std::string> names = {"LSS-HS1", "LSS-ST1", "LSS-HT1", "LSS-ST1", "LSS-HS1"};
  PlantConfig mixed;
  mixed.supply_resistance_ohm = 0.0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(i + 1);
    j.model = names[i];
    j.load.gravity = false;
    mixed.joints.push_back(j);
  }
  MujocoPlant bus(mixed);
  std::vector<std::unique_ptr<MujocoPlant>> alone;
  for (const std::string& name : names) alone.push_back(std::make_unique<MujocoPlant>(single_servo(name, {.gravity = false})));
  const double duty = 0.8;
  // The same duty into every slot of the bus and into each servo alone, `steps` periods.
  const auto drive = [&](int steps) {
    for (int k = 0; k < steps; ++k) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        bus.command(i, DriveCommand{.bridge_enabled = true, .duty = duty});
        alone[i]->command(0, DriveCommand{.bridge_enabled = true, .duty = duty});
        alone[i]->step();
      }
      bus.step();
    }
  };
  for (std::size_t i = 0; i < names.size(); ++i) {
    bus.set_blocked(i, true);
    alone[i]->set_blocked(0, true);
    bus.set_extra_heat_w(i, 0.5 * static_cast<double>(i));
    alone[i]->set_extra_heat_w(0, 0.5 * static_cast<double>(i));
  }
  drive(2000);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const JointReading& a = alone[i]->reading(0);
    const JointReading& b = bus.reading(i);
    EXPECT_EQ(bus.servo_model(i).name, names[i]);
    EXPECT_NEAR(b.motor_current_a, a.motor_current_a, 1e-6 * a.motor_current_a) << names[i] << " in slot " << i;
    EXPECT_NEAR(b.supply_current_a, a.supply_current_a, 1e-6 * a.supply_current_a) << names[i];
    EXPECT_NEAR(b.winding_temp_c, a.winding_temp_c, 1e-6) << names[i];
    EXPECT_NEAR(b.case_temp_c, a.case_temp_c, 1e-6) << names[i];
    EXPECT_NEAR(bus.motor_torque_nm(i), alone[i]->motor_torque_nm(0), 1e-6 * std::abs(alone[i]->motor_torque_nm(0)));
    EXPECT_GT(b.winding_temp_c, 26.0) << "2 s of stall heats the winding";
  }
  // The models' stall torques differ (Ke), so a slot reading another's row would show.
  EXPECT_GT(std::abs(bus.motor_torque_nm(0) - bus.motor_torque_nm(1)), 0.05);
  EXPECT_GT(std::abs(bus.motor_torque_nm(1) - bus.motor_torque_nm(2)), 0.05);
  // Released, each runs up to its own model's speed (back-EMF damping η·Ke²/R).
  for (std::size_t i = 0; i < names.size(); ++i) {
    bus.set_blocked(i, false);
    alone[i]->set_blocked(0, false);
  }
  drive(500);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double v = alone[i]->reading(0).velocity_rad_s;
    EXPECT_NEAR(bus.reading(i).velocity_rad_s, v, 1e-3 * v) << names[i] << " in slot " << i;
  }
  EXPECT_GT(std::abs(bus.reading(0).velocity_rad_s - bus.reading(1).velocity_rad_s), 0.5);
  EXPECT_GT(std::abs(bus.reading(1).velocity_rad_s - bus.reading(2).velocity_rad_s), 0.5);
  EXPECT_EQ(bus.warning_count(), 0);
}

TEST(PlantInput, NonFiniteCommandsAreHarmless) {
  test::WarningGuard guard;
  MujocoPlant plant(single_servo("LSS-ST1", {.gravity = false}));
  plant.command(0, DriveCommand{.bridge_enabled = true, .duty = std::nan("")});
  plant.set_external_torque_mnm(0, std::numeric_limits<double>::infinity());
  plant.set_extra_heat_w(0, std::nan(""));
  for (int k = 0; k < 100; ++k) plant.step();
  EXPECT_TRUE(std::isfinite(plant.reading(0).position_rad));
  EXPECT_EQ(plant.warning_count(), 0);
  EXPECT_THROW(plant.reading(5), std::out_of_range);
}

TEST(PlantBus, AnEmptyBusSteps) {
  test::WarningGuard guard;
  MujocoPlant plant(PlantConfig{});
  EXPECT_EQ(plant.joint_count(), 0u);
  for (int k = 0; k < 10; ++k) plant.step();
  EXPECT_NEAR(plant.time_s(), 0.01, 1e-12);
}

TEST(PlantConfigErrors, BadPeriodAndUnknownModelAreRefused) {
  PlantConfig c = single_servo("LSS-ST1");
  c.period_us = 0;
  EXPECT_THROW(MujocoPlant{c}, PhysicsConfigError);
  c = single_servo("LSS-ZZ1");
  EXPECT_THROW(MujocoPlant{c}, PhysicsConfigError);
}

}  // namespace
}  // namespace lss::physics
