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

/// Accumulators of the protection checks of one servo. The limits are the
/// model's (ModelSpec::protection), read in place: a Protection is 40 bytes,
/// so a servo's per-period state stays in few cache lines.
class Protection {
 public:
  /// Keeps a reference to limits (they must outlive it: a model's spec does).
  explicit Protection(const ProtectionLimits& limits) : limits_(&limits) {}
  Protection(ProtectionLimits&&) = delete;  // a temporary would dangle

  /// One period of sensors; returns the first limit violated now, or None.
  /// Priority when several trip at once: temperature, voltage, current.
  /// soft_limit_time_us is the current soft-limit time in force (SCSL): the
  /// current may stay above the continuous limit this long before reason 1.
  SafeReason update(const physics::JointReading& sensors, double period_s, std::int64_t soft_limit_time_us);
  /// The same with the limits' own soft-limit time (the model's SCSL default).
  SafeReason update(const physics::JointReading& sensors, double period_s) {
    return update(sensors, period_s, limits_->soft_limit_time_us);
  }

  /// Forgets the accumulated history (power-on, RESET).
  void reset();

  double i2t_excess_a2s() const { return i2t_a2s_; }

 private:
  const ProtectionLimits* limits_;
  double i2t_a2s_ = 0.0;
  double peak_time_s_ = 0.0;
  double voltage_bad_s_ = 0.0;
  double above_continuous_s_ = 0.0;
};

}  // namespace lss::servo
