// The full firmware (lss_servo's Servo) on the MuJoCo plant, in virtual time:
// status 3 → 4 → 5 → 6 on a long move, a D move's peak speed and acceleration
// against SD and AA, a blocked joint reporting 9, every safe-mode reason tripping
// and re-tripping after RESET while still violated, idle QC and QV/QT from physics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "emulator/physics/servo_model.hpp"
#include "emulator/servo/servo.hpp"
#include "protocol/parser.hpp"
#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr TimeUs kBootUs = 1'250'000;

/// One Servo driving joint 0 of a generated MujocoPlant.
class PhysicsRig {
 public:
  explicit PhysicsRig(const std::string& model = "LSS-ST1", HornLoad load = {.gravity = false},
                      std::int32_t supply_mv = 12000)
      : plant_(test::single_servo(model, load, supply_mv)), servo_(identity(model), servo::ServoTiming{}, store_) {}

  static servo::ServoIdentity identity(const std::string& model) {
    servo::ServoIdentity id;
    id.model = model;
    id.serial = 4242;
    id.factory_id = 0;
    return id;
  }

  void boot() {
    servo_.power_on(now_);
    run_for(kBootUs + 5'000);
  }

  void send(const std::string& text) {
    const std::string line = text + "\r";
    for (const char c : line) {
      if (auto f = parser_.push(static_cast<std::uint8_t>(c))) {
        servo_.on_frame(*f, now_, [this](const protocol::Reply& r, TimeUs) { replies_.emplace_back(r.view()); });
      }
    }
  }

  /// The integer value of a query's reply (`#0QC` → 70 from `*0QC70`).
  std::int64_t query_int(const std::string& text, const std::string& letters) {
    replies_.clear();
    send(text);
    if (replies_.size() != 1) {
      ADD_FAILURE() << text << ": " << replies_.size() << " replies";
      return -1;
    }
    const std::string& r = replies_.front();
    const std::string head = "*0" + letters;
    if (r.rfind(head, 0) != 0) {
      ADD_FAILURE() << text << " → " << r;
      return -1;
    }
    return std::stoll(r.substr(head.size()));
  }

  int status() { return static_cast<int>(query_int("#0Q", "Q")); }
  int safe_reason() { return static_cast<int>(query_int("#0Q1", "Q")); }

  void step() {
    now_ += plant_.period_us();
    servo_.tick(now_);
    plant_.command(0, servo_.control(plant_.reading(0), now_, static_cast<double>(plant_.period_us()) * 1e-6));
    plant_.step();
  }

  void run_for(TimeUs us, const std::function<void()>& each = {}) {
    const TimeUs end = now_ + us;
    while (now_ < end) {
      step();
      if (each) each();
    }
  }

  MujocoPlant& plant() { return plant_; }
  servo::Servo& servo() { return servo_; }
  TimeUs now() const { return now_; }

 private:
  test::WarningGuard guard_;
  MujocoPlant plant_;
  servo::MemoryEepromStore store_;
  servo::Servo servo_;
  protocol::Parser parser_;
  std::vector<std::string> replies_;
  TimeUs now_ = 0;
};

TEST(ServoOnPhysics, LongMovePassesAcceleratingTravelingDeceleratingHolding) {
  PhysicsRig rig;
  rig.boot();
  rig.send("#0SD1800");  // 180.0 °/s
  rig.send("#0D3000");   // 300°: a long cruise
  std::vector<int> seen;
  rig.run_for(3'000'000, [&] {
    const int s = rig.servo().snapshot().status;
    if (seen.empty() || seen.back() != s) seen.push_back(s);
  });
  EXPECT_EQ(seen, (std::vector<int>{3, 4, 5, 6}));
  EXPECT_NEAR(rig.plant().reading(0).position_rad * kDegPerRad, 300.0, 1.0);
  EXPECT_EQ(rig.plant().warning_count(), 0);
}

struct MoveCase {
  const char* model;
  int sd_ddeg_s;
  int aa;  ///< units of 10 °/s², 1..100 (the page)
  HornLoad load;
};

class ServoMoveOnPhysics : public ::testing::TestWithParam<MoveCase> {};

TEST_P(ServoMoveOnPhysics, PeakSpeedAndAccelerationMatchSDAndAA) {
  const MoveCase& mc = GetParam();
  PhysicsRig rig(mc.model, mc.load);
  rig.boot();
  rig.send("#0SD" + std::to_string(mc.sd_ddeg_s));
  rig.send("#0AA" + std::to_string(mc.aa));
  rig.send("#0AD" + std::to_string(mc.aa));
  rig.send("#0D3600");  // 360°
  const double vmax = mc.sd_ddeg_s / 10.0;
  double peak = 0.0;
  double t_lo = -1.0, t_hi = -1.0;  // crossings of 20 % and 80 % of vmax while accelerating
  const double t0 = static_cast<double>(rig.now()) * 1e-6;
  rig.run_for(4'000'000, [&] {
    const double v = rig.plant().reading(0).velocity_rad_s * kDegPerRad;
    const double t = static_cast<double>(rig.now()) * 1e-6 - t0;
    peak = std::max(peak, v);
    if (t_lo < 0 && v >= 0.2 * vmax) t_lo = t;
    if (t_hi < 0 && v >= 0.8 * vmax) t_hi = t;
  });
  EXPECT_NEAR(peak, vmax, 0.10 * vmax) << mc.model;
  ASSERT_GT(t_hi, t_lo);
  const double accel = 0.6 * vmax / (t_hi - t_lo);
  EXPECT_NEAR(accel, mc.aa * 10.0, 0.10 * mc.aa * 10.0) << mc.model;
  EXPECT_NEAR(rig.plant().reading(0).position_rad * kDegPerRad, 360.0, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Moves, ServoMoveOnPhysics,
                         ::testing::Values(MoveCase{"LSS-ST1", 1800, 100, {.gravity = false}},
                                           MoveCase{"LSS-ST1", 3000, 50, {.inertia_kg_m2 = 0.002, .gravity = false}},
                                           MoveCase{"LSS-HS1", 3600, 80, {.gravity = false}},
                                           MoveCase{"LSS-HT1", 1500, 60, {.gravity = false}}));

TEST(ServoOnPhysics, BlockedJointReportsBlocked) {
  PhysicsRig rig;
  rig.boot();
  rig.plant().set_blocked(0, true);
  rig.send("#0D900");
  rig.run_for(400'000);
  EXPECT_EQ(rig.status(), 9);
  EXPECT_NEAR(rig.plant().reading(0).motor_current_a, 3.88, 0.4);
  EXPECT_LT(std::abs(rig.plant().reading(0).position_rad), 1e-3);
}

// At 6 V the ST1 turns at most ~4.7 rad/s (270 °/s): asked for 360 °/s it cannot
// follow the profile and reports stuck (8), not blocked (it is moving).
TEST(ServoOnPhysics, TooFastForTheSupplyReportsStuck) {
  PhysicsRig rig("LSS-ST1", {.gravity = false}, 6000);
  rig.boot();
  rig.send("#0SD3600");
  rig.send("#0D18000");  // five turns
  std::vector<int> seen;
  rig.run_for(2'000'000, [&] {
    const int s = rig.servo().snapshot().status;
    if (seen.empty() || seen.back() != s) seen.push_back(s);
  });
  EXPECT_NE(std::find(seen.begin(), seen.end(), 8), seen.end()) << ::testing::PrintToString(seen);
  EXPECT_EQ(std::find(seen.begin(), seen.end(), 9), seen.end()) << ::testing::PrintToString(seen);
  EXPECT_GT(rig.plant().reading(0).velocity_rad_s, 4.0);
}

// Every model's factory speed (what the firmware boots with) can be followed at 12 V.
class ServoDefaultSpeed : public ::testing::TestWithParam<std::string> {};

TEST_P(ServoDefaultSpeed, IsFollowedWithoutStuckAt12V) {
  PhysicsRig rig(GetParam(), {.gravity = false});
  rig.boot();
  rig.send("#0D9000");  // 900°
  std::vector<int> seen;
  rig.run_for(8'000'000, [&] {
    const int s = rig.servo().snapshot().status;
    if (seen.empty() || seen.back() != s) seen.push_back(s);
  });
  EXPECT_EQ(seen, (std::vector<int>{3, 4, 5, 6})) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Models, ServoDefaultSpeed, ::testing::Values("LSS-ST1", "LSS-HS1", "LSS-HT1"),
                         [](const auto& info) {
                           std::string s = info.param;
                           s.erase(std::remove(s.begin(), s.end(), '-'), s.end());
                           return s;
                         });

TEST(ServoOnPhysics, IdleCurrentVoltageAndTemperatureComeFromPhysics) {
  PhysicsRig rig("LSS-ST1", {.gravity = false}, 11100);
  rig.boot();
  rig.run_for(100'000);
  EXPECT_NEAR(static_cast<double>(rig.query_int("#0QC", "QC")), 70.0, 10.0);
  EXPECT_NEAR(static_cast<double>(rig.query_int("#0QV", "QV")), 11100.0, 5.0);
  EXPECT_EQ(rig.query_int("#0QT", "QT"), 250);
  rig.plant().set_supply_mv(7400);
  rig.run_for(50'000);
  EXPECT_NEAR(static_cast<double>(rig.query_int("#0QV", "QV")), 7400.0, 5.0);
}

TEST(ServoOnPhysics, HoldingCurrentRisesWithGravityLoad) {
  PhysicsRig light("LSS-ST1", {.mass_kg = 0.0, .arm_m = 0.1});
  PhysicsRig heavy("LSS-ST1", {.mass_kg = 0.5, .arm_m = 0.1});
  for (PhysicsRig* rig : {&light, &heavy}) {
    rig->boot();
    rig->send("#0D0");
    rig->run_for(1'500'000);
  }
  EXPECT_GT(heavy.query_int("#0QC", "QC"), light.query_int("#0QC", "QC") + 50);
}

// Each safe-mode reason: trips (status 10, Q1 reason, limp), RESET clears the
// latch, and it trips again at once while the condition still holds.
TEST(ServoOnPhysics, OverTemperatureTripsAndRetripsAfterReset) {
  PhysicsRig rig;
  rig.boot();
  rig.send("#0D450");
  rig.run_for(500'000);
  rig.plant().set_temperatures_c(0, 90.0, 86.0);
  rig.run_for(20'000);
  EXPECT_EQ(rig.status(), 10);
  EXPECT_EQ(rig.safe_reason(), 3);
  EXPECT_FALSE(rig.plant().reading(0).duty_applied != 0.0) << "safe mode is limp";
  rig.send("#0RESET");
  rig.run_for(kBootUs + 50'000);
  EXPECT_EQ(rig.safe_reason(), 3) << "still hot: trips again";
  rig.plant().set_temperatures_c(0, 40.0, 40.0);
  rig.send("#0RESET");
  rig.run_for(kBootUs + 50'000);
  EXPECT_EQ(rig.safe_reason(), 0);
  EXPECT_NE(rig.status(), 10);
}

TEST(ServoOnPhysics, HeatInjectionReachesTheLimitThroughTheThermalModel) {
  PhysicsRig rig;
  rig.boot();
  rig.plant().set_extra_heat_w(0, 20.0);  // a hot environment: ~4 minutes to 85 °C
  int reason = 0;
  for (int s = 0; s < 900 && reason == 0; ++s) {
    rig.run_for(1'000'000);
    reason = rig.safe_reason();
  }
  EXPECT_EQ(reason, 3);
  EXPECT_GE(rig.plant().reading(0).case_temp_c, 85.0);
  EXPECT_LT(rig.plant().reading(0).case_temp_c, 86.0) << "tripped as soon as it crossed";
}

TEST(ServoOnPhysics, SupplyOutOfRangeTripsAndRetripsAfterReset) {
  PhysicsRig rig;
  rig.boot();
  rig.plant().set_supply_mv(15000);
  rig.run_for(100'000);
  EXPECT_EQ(rig.status(), 10);
  EXPECT_EQ(rig.safe_reason(), 2);
  rig.send("#0RESET");
  rig.run_for(kBootUs + 100'000);
  EXPECT_EQ(rig.safe_reason(), 2);
  rig.plant().set_supply_mv(12000);
  rig.send("#0RESET");
  rig.run_for(kBootUs + 100'000);
  EXPECT_EQ(rig.safe_reason(), 0);
}

TEST(ServoOnPhysics, StallCurrentTripsOverCurrentAndRetripsAfterReset) {
  PhysicsRig rig;
  rig.boot();
  rig.plant().set_blocked(0, true);
  rig.send("#0D900");
  rig.run_for(2'000'000);
  EXPECT_EQ(rig.status(), 10);
  EXPECT_EQ(rig.safe_reason(), 1);
  EXPECT_EQ(rig.plant().reading(0).motor_current_a, 0.0) << "limp: the bridge is open";
  rig.send("#0RESET");
  rig.run_for(kBootUs + 10'000);
  rig.send("#0D900");  // still blocked: the stall current trips it again
  rig.run_for(2'000'000);
  EXPECT_EQ(rig.safe_reason(), 1);
}

// ---- newer firmware commands on the MuJoCo plant (DESIGN.md "Newer firmware")

TEST(ServoOnPhysics, RawDutyMoveSpinsAtTheMotorModelsSpeed) {
  PhysicsRig rig("LSS-ST1", {.gravity = false}, 12000);
  rig.boot();
  rig.send("#0RDM500");
  rig.run_for(1'500'000);
  EXPECT_EQ(rig.query_int("#0QMD", "QMD"), 500);
  const ServoModel* m = ServoModelTable::builtin().find("LSS-ST1");
  ASSERT_NE(m, nullptr);
  // no-load speed of the motor model at half duty; friction takes a little off
  const double no_load_ddeg_s = 0.5 * 12.0 / m->ke_v_s_rad * kDegPerRad * 10.0;
  const double measured = static_cast<double>(rig.query_int("#0QWD", "QWD"));
  EXPECT_LT(measured, no_load_ddeg_s);
  EXPECT_GT(measured, 0.85 * no_load_ddeg_s);
}

TEST(ServoOnPhysics, TorqueMaximumCapsStallCurrent) {
  std::int64_t qc[2] = {0, 0};
  double motor_a[2] = {0.0, 0.0};
  for (int capped = 0; capped < 2; ++capped) {
    PhysicsRig rig;
    rig.boot();
    if (capped) rig.send("#0CGM300");
    rig.plant().set_blocked(0, true);
    rig.send("#0D900");
    rig.run_for(150'000);
    qc[capped] = rig.query_int("#0QC", "QC");
    motor_a[capped] = std::fabs(rig.plant().reading(0).motor_current_a);
  }
  const ServoModel* m = ServoModelTable::builtin().find("LSS-ST1");
  ASSERT_NE(m, nullptr);
  // the motor's current (torque) at 30 % of the stall current; QC (the supply's, PWM-averaged) far lower
  EXPECT_GT(motor_a[0], 0.8 * m->ref_stall_current_12v_a);
  EXPECT_NEAR(motor_a[1], 0.3 * m->ref_stall_current_12v_a, 0.05 * m->ref_stall_current_12v_a);
  EXPECT_LT(qc[1], qc[0] / 2);
}

TEST(ServoOnPhysics, HoldingDeadbandLowersHoldingCurrentUnderGravity) {
  PhysicsRig plain("LSS-ST1", {.mass_kg = 0.5, .arm_m = 0.1});
  PhysicsRig banded("LSS-ST1", {.mass_kg = 0.5, .arm_m = 0.1});
  for (PhysicsRig* rig : {&plain, &banded}) {
    rig->boot();
    if (rig == &banded) rig->send("#0CHD300");
    rig->send("#0D0");
    rig->run_for(1'500'000);
  }
  EXPECT_LT(banded.query_int("#0QC", "QC"), plain.query_int("#0QC", "QC") - 50);
  // it sags within the band, toward where the load needs less torque
  const auto sag = std::abs(banded.query_int("#0QD", "QD"));
  EXPECT_GT(sag, std::abs(plain.query_int("#0QD", "QD")) + 20);
  EXPECT_LE(sag, 310);
}

TEST(ServoOnPhysics, PushedOutsideTheLimitsReportsSevenAndIsDrivenBack) {
  PhysicsRig rig;
  rig.boot();
  rig.send("#0CLE1");
  rig.send("#0CLP300");
  rig.send("#0D295");
  rig.run_for(1'000'000);
  EXPECT_EQ(rig.status(), 6);
  rig.plant().set_external_torque_mnm(0, 800.0);  // pushes the horn past LP
  rig.run_for(500'000);
  EXPECT_GT(rig.query_int("#0QD", "QD"), 310);
  EXPECT_EQ(rig.status(), 7);
  rig.plant().set_external_torque_mnm(0, 0.0);
  rig.run_for(500'000);
  EXPECT_NEAR(static_cast<double>(rig.query_int("#0QD", "QD")), 295.0, 5.0);
  EXPECT_EQ(rig.status(), 6);
}

TEST(ServoOnPhysics, SoftLimitTimeShortensTheStallTrip) {
  TimeUs trip_us[2] = {0, 0};
  for (int soft = 0; soft < 2; ++soft) {
    PhysicsRig rig;
    rig.boot();
    if (soft) rig.send("#0SCSL100");
    rig.plant().set_blocked(0, true);
    rig.send("#0D900");
    const TimeUs start = rig.now();
    while (rig.servo().snapshot().safe_mode_reason == 0 && rig.now() - start < 2'000'000) rig.step();
    EXPECT_EQ(rig.servo().snapshot().safe_mode_reason, 1);
    trip_us[soft] = rig.now() - start;
  }
  // SCSL100: 100 ms after the current first exceeds the continuous limit (it
  // takes a few tens of ms to rise as the profile's reference runs away)
  EXPECT_GE(trip_us[1], 100'000);
  EXPECT_LT(trip_us[1], 200'000);
  EXPECT_GT(trip_us[0], trip_us[1] + 150'000) << "the default trips later (I2t budget)";
}

}  // namespace
}  // namespace lss::physics
