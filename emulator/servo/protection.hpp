// Safe-mode detection from the sensors (Q1 reasons): case temperature, bus
// voltage range, peak current held too long, an I²t budget, and the current
// above the continuous limit longer than the soft-limit time (SCSL). Pure: fed one
// physics period at a time; the Servo latches the result until RESET.
#pragma once

#include <cstdint>

#include "emulator/physics/plant.hpp"
#include "emulator/servo/model_table.hpp"

namespace lss::servo {

/// Q1 values.
enum class SafeReason : std::uint8_t { None = 0, Current = 1, Voltage = 2, Temperature = 3 };

/// Accumulators of the protection checks of one servo.
class Protection {
 public:
  explicit Protection(const ProtectionLimits& limits) : limits_(limits) {}

  /// One period of sensors; returns the first limit violated now, or None.
  /// Priority when several trip at once: temperature, voltage, current.
  SafeReason update(const physics::JointReading& sensors, double period_s);

  /// Forgets the accumulated history (power-on, RESET).
  void reset();

  /// The current soft-limit time (SCSL): the current may stay above the
  /// continuous limit this long before reason 1.
  void set_soft_limit_time_us(std::int64_t us) { limits_.soft_limit_time_us = us; }

  double i2t_excess_a2s() const { return i2t_a2s_; }

 private:
  ProtectionLimits limits_;
  double i2t_a2s_ = 0.0;
  double peak_time_s_ = 0.0;
  double voltage_bad_s_ = 0.0;
  double above_continuous_s_ = 0.0;
};

}  // namespace lss::servo
