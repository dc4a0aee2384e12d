// Behaviour of the commands past the protocol page (DESIGN.md "Newer firmware")
// on the kinematic rig, in virtual time: AA0/AD0 (no ramp), position limits
// (targets held inside, status 7 outside and driven back, wheel stopping at a
// limit), RDM/QMD open loop, SCSL, QF3/QM/QCR. The MuJoCo side (RDM speed, CGM,
// CHD, external torque, stall trip time) is in tests/physics/servo_physics_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emulator/servo/model_table.hpp"
#include "servo_rig.hpp"

namespace lss::servo::test {
namespace {

TEST(NewerFirmware, AccelerationZeroMeansNoRamp) {
  Rig r;
  r.boot();
  r.send("#0AA0");
  r.send("#0AD0");
  EXPECT_EQ(r.query("#0QAA"), "*0QAA0");
  EXPECT_EQ(r.query("#0QAD"), "*0QAD0");
  r.send("#0SD900");
  r.send("#0D900");
  r.run_for(3000);
  // at once at the cruise speed: no ramp (the motor is the limit)
  EXPECT_NEAR(reply_value(r.query("#0QWD"), "*0QWD"), 900, 20);
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD900");
  r.send("#0CAA0");
  EXPECT_EQ(r.query("#0QAA1"), "*0QAA0");
}

TEST(NewerFirmware, MovesBeyondAnEnabledLimitStopAtTheLimit) {
  Rig r;
  r.boot();
  r.send("#0CLP450");
  r.send("#0CLN-300");
  r.send("#0D900");  // limits not enabled yet
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD900");
  EXPECT_EQ(r.query("#0QLE"), "*0QLE0");
  r.send("#0D0");
  r.settle();
  r.send("#0CLE1");
  r.send("#0D900");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD450");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT450");
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  r.send("#0MD-2000");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD-300");
  r.send("#0P2500");  // pulse moves too
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD450");
}

TEST(NewerFirmware, WheelStopsAtAnEnabledLimit) {
  Rig r;
  r.boot();
  r.send("#0CLE1");
  r.send("#0CLP600");
  r.send("#0WD900");
  r.run_for(3'000'000);
  EXPECT_NEAR(reply_value(r.query("#0QD"), "*0QD"), 600, 30);
  EXPECT_EQ(r.query("#0QWD"), "*0QWD0");
}

TEST(NewerFirmware, OutsideTheLimitsReportsSevenAndIsDrivenBack) {
  Rig r;
  r.boot();
  r.send("#0D800");
  r.settle();
  r.send("#0CLP400");
  r.send("#0CLE1");  // now held outside: status 7, then driven back inside
  r.step();
  EXPECT_EQ(r.query("#0Q"), "*0Q7");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD400");
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  r.send("#0CLE0");
  EXPECT_EQ(r.query("#0QLP1"), "*0QLP400");
  EXPECT_EQ(r.query("#0QLN"), "*0QLN-1800");
}

TEST(NewerFirmware, RawDutyMoveIsOpenLoopUntilTheNextMotionCommand) {
  Rig r;
  r.boot();
  r.send("#0D0");
  r.settle();
  r.send("#0RDM500");
  r.run_for(200'000);
  EXPECT_EQ(r.query("#0QMD"), "*0QMD500");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT");  // no target
  const ModelSpec& m = model_spec("LSS-ST1");
  const double expect_deg_s = 0.5 * r.reading().bus_voltage_v / m.motor.ke_v_s_rad / kRadPerDeg;
  EXPECT_NEAR(reply_value(r.query("#0QWD"), "*0QWD") / 10.0, expect_deg_s, 0.02 * expect_deg_s);
  EXPECT_EQ(r.query("#0Q"), "*0Q4");
  r.send("#0RDM-250");
  r.run_for(10'000);
  EXPECT_EQ(r.query("#0QMD"), "*0QMD-250");
  r.send("#0G-1");  // gyre mirrors the user's direction, not the duty reported
  r.run_for(10'000);
  EXPECT_EQ(r.query("#0QMD"), "*0QMD-250");
  r.send("#0H");
  r.run_for(10'000);
  EXPECT_EQ(r.query("#0QWD"), "*0QWD0");
  EXPECT_NE(r.query("#0QMD"), "*0QMD-250");
}

TEST(NewerFirmware, SoftLimitTimeTripsSafeModeOne) {
  const ModelSpec& m = model_spec("LSS-ST1");
  for (const int scsl_ms : {0, 1000}) {  // 0: the model's default
    Rig r;
    r.boot();
    if (scsl_ms > 0) r.send("#0SCSL" + std::to_string(scsl_ms));
    const int want_ms = scsl_ms > 0 ? scsl_ms : static_cast<int>(m.protection.soft_limit_time_us / 1000);
    EXPECT_EQ(r.query("#0QCSL"), "*0QCSL" + std::to_string(want_ms));
    r.send("#0H");
    // just above the continuous current: the I²t budget lasts far longer than either time
    r.reading().motor_current_a = m.protection.continuous_current_a + 0.05;
    r.run_for(static_cast<TimeUs>(want_ms - 50) * 1000);
    EXPECT_EQ(r.query("#0Q1"), "*0Q0") << scsl_ms;
    r.run_for(100'000);
    EXPECT_EQ(r.query("#0Q1"), "*0Q1") << scsl_ms;
  }
}

TEST(NewerFirmware, IdentityAndStoredOnlyValues) {
  Rig r("LSS-HT1");
  r.boot();
  EXPECT_EQ(r.query("#0QM"), "*0QM" + std::to_string(model_spec("LSS-HT1").model_code));
  EXPECT_EQ(r.query("#0QCR"), "*0QCR0");
  EXPECT_EQ(r.query("#0QF3"), "*0QF" + std::string(model_spec("LSS-HT1").firmware_dotted));
  EXPECT_EQ(r.query("#0QF1"), "*0QF370");
  EXPECT_TRUE(r.silent("#0QF4"));  // unknown modifiers stay silent
  EXPECT_TRUE(r.silent("#0QLE4"));
  r.send("#0CPO1");
  r.send("#0Y1");
  EXPECT_EQ(r.query("#0QPO"), "*0QPO1");
  EXPECT_EQ(r.query("#0QY1"), "*0QY1");
  r.send("#0CGM400");
  r.send("#0CHD20");
  EXPECT_EQ(r.query("#0QTQM"), "*0QTQM400");
  EXPECT_EQ(r.query("#0QHD"), "*0QHD20");
}

}  // namespace
}  // namespace lss::servo::test
