// Unit tests of the pure protection checks: each Q1 reason, debounce, I²t.
#include <gtest/gtest.h>

#include <cmath>

#include "emulator/servo/protection.hpp"

namespace lss::servo {
namespace {

physics::JointReading nominal() {
  physics::JointReading s;
  s.bus_voltage_v = 11.1;
  s.case_temp_c = 30.0;
  return s;
}

TEST(Protection, NominalNeverTrips) {
  const ProtectionLimits lim;
  Protection p(lim);
  for (int i = 0; i < 100000; ++i) ASSERT_EQ(p.update(nominal(), 1e-3), SafeReason::None);
}

TEST(Protection, TemperatureAtTheLimit) {
  const ProtectionLimits lim;
  Protection p(lim);
  auto s = nominal();
  s.case_temp_c = 84.9;
  EXPECT_EQ(p.update(s, 1e-3), SafeReason::None);
  s.case_temp_c = 85.0;
  EXPECT_EQ(p.update(s, 1e-3), SafeReason::Temperature);
}

TEST(Protection, VoltageIsDebounced) {
  ProtectionLimits lim;
  Protection p(lim);
  auto s = nominal();
  s.bus_voltage_v = 4.0;
  for (int i = 0; i < lim.voltage_debounce_us / 1000 - 1; ++i) ASSERT_EQ(p.update(s, 1e-3), SafeReason::None);
  EXPECT_EQ(p.update(s, 1e-3), SafeReason::Voltage);
  p.reset();
  EXPECT_EQ(p.update(nominal(), 1e-3), SafeReason::None);
  s.bus_voltage_v = NAN;
  for (int i = 0; i < 30; ++i) p.update(s, 1e-3);
  EXPECT_EQ(p.update(s, 1e-3), SafeReason::Voltage);
}

TEST(Protection, I2tBudgetTripsOnSustainedOverCurrent) {
  ProtectionLimits lim;
  lim.peak_current_a = 100.0;  // isolate I²t
  Protection p(lim);
  auto s = nominal();
  s.motor_current_a = 2.0;
  const double expect_ms = lim.i2t_budget_a2s / (4.0 - lim.continuous_current_a * lim.continuous_current_a) * 1e3;
  int ms = 0;
  while (p.update(s, 1e-3) == SafeReason::None && ms < 100000) ++ms;
  EXPECT_NEAR(ms, expect_ms, 3);
  // below the continuous current the accumulator drains and never trips
  Protection q(lim);
  s.motor_current_a = 1.0;
  for (int i = 0; i < 100000; ++i) ASSERT_EQ(q.update(s, 1e-3), SafeReason::None);
  EXPECT_EQ(q.i2t_excess_a2s(), 0.0);
}

TEST(Protection, TheSoftLimitTimeInForceDecidesReasonOne) {
  ProtectionLimits lim;
  lim.peak_current_a = 100.0;   // isolate the soft limit
  lim.i2t_budget_a2s = 1e9;
  lim.soft_limit_time_us = 50'000;  // the model's default: 50 ms
  auto s = nominal();
  s.motor_current_a = lim.continuous_current_a + 0.1;
  auto periods_to_trip = [&](auto&& update) {
    int n = 0;
    while (update(s) == SafeReason::None && n < 100000) ++n;
    return n + 1;
  };
  Protection by_default(lim);
  EXPECT_NEAR(periods_to_trip([&](const auto& r) { return by_default.update(r, 1e-3); }), 50, 1);
  Protection in_force(lim);  // a session SCSL of 20 ms wins over the default
  EXPECT_NEAR(periods_to_trip([&](const auto& r) { return in_force.update(r, 1e-3, 20'000); }), 20, 1);
}

TEST(Protection, TemperatureWinsOverOtherReasons) {
  const ProtectionLimits lim;
  Protection p(lim);
  auto s = nominal();
  s.case_temp_c = 90.0;
  s.bus_voltage_v = 20.0;
  s.motor_current_a = 50.0;
  EXPECT_EQ(p.update(s, 1.0), SafeReason::Temperature);
}

}  // namespace
}  // namespace lss::servo
