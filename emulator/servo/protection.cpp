// Safe-mode detection (see protection.hpp).
#include "emulator/servo/protection.hpp"

#include <algorithm>
#include <cmath>

namespace lss::servo {

void Protection::reset() {
  i2t_a2s_ = 0.0;
  peak_time_s_ = 0.0;
  voltage_bad_s_ = 0.0;
  above_continuous_s_ = 0.0;
}

SafeReason Protection::update(const physics::JointReading& s, double period_s, std::int64_t soft_limit_time_us) {
  const ProtectionLimits& limits = *limits_;
  const double dt = std::isfinite(period_s) && period_s > 0 ? period_s : 0.0;

  const double case_dc = s.case_temp_c * 10.0;
  const bool hot = !std::isfinite(case_dc) || case_dc >= limits.case_temp_limit_dc;

  const double mv = s.bus_voltage_v * 1000.0;
  const bool volt_bad = !std::isfinite(mv) || mv < limits.voltage_min_mv || mv > limits.voltage_max_mv;
  voltage_bad_s_ = volt_bad ? voltage_bad_s_ + dt : 0.0;
  const bool volt_trip = volt_bad && voltage_bad_s_ * 1e6 >= limits.voltage_debounce_us;

  const double i = std::isfinite(s.motor_current_a) ? std::fabs(s.motor_current_a) : 0.0;
  peak_time_s_ = i >= limits.peak_current_a ? peak_time_s_ + dt : 0.0;
  const double ic = limits.continuous_current_a;
  i2t_a2s_ = std::max(0.0, i2t_a2s_ + (i * i - ic * ic) * dt);
  const bool current_trip = peak_time_s_ * 1e6 >= limits.peak_current_time_us && peak_time_s_ > 0.0;
  const bool i2t_trip = i2t_a2s_ > limits.i2t_budget_a2s;
  above_continuous_s_ = i > ic ? above_continuous_s_ + dt : 0.0;
  const bool soft_trip = above_continuous_s_ > 0.0 && above_continuous_s_ * 1e6 >= static_cast<double>(soft_limit_time_us);

  if (hot) return SafeReason::Temperature;
  if (volt_trip) return SafeReason::Voltage;
  if (current_trip || i2t_trip || soft_trip) return SafeReason::Current;
  return SafeReason::None;
}

}  // namespace lss::servo
