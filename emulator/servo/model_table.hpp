// Per-model facts the firmware needs: factory EEPROM values (the parameter
// table's defaults, with the model's own where a row says so), firmware version
// numbers, physical speed limits, protection (safe-mode) limits and the motor
// constants the control law uses. Physical figures (default and no-load speed,
// protection limits, motor constants) come from THE physics data table,
// models/servo-models.toml (physics::ServoModelTable::builtin()); the
// firmware-only figures (versions, I²t budget, debounce, status thresholds)
// live in model_table.cpp with their provenance. Nothing is buried in servo.cpp.
#pragma once

#include <cstdint>
#include <string_view>

#include "emulator/servo/controller.hpp"
#include "emulator/servo/parameter_binding.hpp"

namespace lss::servo {

/// Safe-mode limits (Q1 reasons 1–3).
struct ProtectionLimits {
  std::int32_t case_temp_limit_dc = 850;     ///< ≥ this case temperature → reason 3
  std::int32_t voltage_min_mv = 4500;        ///< below → reason 2
  std::int32_t voltage_max_mv = 13500;       ///< above → reason 2
  std::int32_t voltage_debounce_us = 20'000; ///< out of range this long before it counts
  double peak_current_a = 3.0;               ///< |I| at or above this ...
  std::int32_t peak_current_time_us = 500'000;  ///< ... this long → reason 1
  double continuous_current_a = 1.5;         ///< I²t accumulates (I² − Ic²)·dt above this
  double i2t_budget_a2s = 6.0;               ///< accumulated excess over this → reason 1
  std::int64_t soft_limit_time_us = 10'000'000;  ///< above continuous_current_a this long → reason 1 (SCSL default)
};

/// Everything per model.
struct ModelSpec {
  std::string_view model;                    ///< "LSS-ST1", "LSS-HS1", "LSS-HT1"
  std::int32_t firmware_version = 370;       ///< QF
  std::int32_t firmware_detail[2] = {370, 0};  ///< QF1, QF2
  std::string_view firmware_dotted = "370.1.4";  ///< QF3: three dotted integers
  std::int32_t model_code = 1;               ///< QM
  double stall_current_a = 3.9;              ///< at 12 V: CGM's 1000 per mille
  std::int32_t physical_max_speed_ddeg_s = 3900;  ///< no-load speed at 12 V: SD/WD are capped here
  FactoryValues factory{};                   ///< factory EEPROM value per parameter row (identity rows: 0)
  ProtectionLimits protection;
  ControllerMotor motor;                     ///< constants the control law needs
};

/// The spec of a model; unknown names get the LSS-ST1 row. Throws
/// physics::PhysicsConfigError if the embedded physics table is unusable.
const ModelSpec& model_spec(std::string_view model);

/// Detection thresholds of the status logic (Q 2, 7, 8, 9), firmware-internal choices.
struct StatusThresholds {
  double free_speed_deg_s = 3.0;         ///< a limp horn turning faster than this is "free moving" (2)
  double settle_error_deg = 1.0;         ///< EM0: within this of the target counts as arrived
  double stuck_error_deg = 5.0;          ///< reference − position beyond this ...
  std::int32_t stuck_time_us = 200'000;  ///< ... this long → stuck (8), or blocked (9) at full duty
  double blocked_duty_fraction = 0.95;   ///< |duty| ≥ this × the duty cap counts as full duty
};
inline constexpr StatusThresholds kStatusThresholds{};

}  // namespace lss::servo
