// The one data table of per-model firmware facts (see model_table.hpp).
//
// Provenance of each value:
//  - From the protocol page (reference/lss-protocol.txt): origin 0, angular range 1800,
//    LED 0, gyre 1, AA/AD 100 (units of 10 °/s²), ID 0, baud 115200, no first
//    position, serial mode, safe mode at 85 °C case temperature, AH/AS ranges.
//  - From DESIGN.md ("What real host software expects"): FPC 5, MMD 1023, firmware
//    370 features; the default max speed must be well over 100 °/s.
//  - ASSUMPTIONS (no public figure found; chosen to be plausible, change here only):
//    physical and default max speeds per model, AH default 4, AS default 0, QF1–3
//    meaning (QF1 = version, QF2 = build, QF3 = hardware revision), the voltage
//    range 4.5–13.5 V, peak/continuous currents and the I²t budget, the EM0
//    acceleration, and the motor constants (to be replaced by models/ when the
//    physics engineer's table lands).
#include "emulator/servo/model_table.hpp"

#include <array>

namespace lss::servo {
namespace {

ModelSpec make_st1() {
  ModelSpec s;
  s.model = "LSS-ST1";
  s.physical_max_speed_ddeg_s = 3900;  // assumption: ~65 rpm no-load at 12 V
  s.defaults.max_speed_ddeg_s = 3600;  // assumption: 360 °/s (60 rpm)
  s.protection.peak_current_a = 2.5;   // assumption
  s.protection.continuous_current_a = 1.2;
  s.protection.i2t_budget_a2s = 6.0;
  return s;
}

ModelSpec make_hs1() {
  ModelSpec s;
  s.model = "LSS-HS1";
  s.physical_max_speed_ddeg_s = 10000;  // assumption: high-speed gearing, ~2.5× the ST1
  s.defaults.max_speed_ddeg_s = 9000;
  s.protection.peak_current_a = 2.5;
  s.protection.continuous_current_a = 1.2;
  s.protection.i2t_budget_a2s = 6.0;
  return s;
}

ModelSpec make_ht1() {
  ModelSpec s;
  s.model = "LSS-HT1";
  s.physical_max_speed_ddeg_s = 2100;  // assumption: high-torque gearing, ~0.55× the ST1
  s.defaults.max_speed_ddeg_s = 1800;  // 180 °/s: still well over 100 °/s
  s.protection.peak_current_a = 3.0;
  s.protection.continuous_current_a = 1.5;
  s.protection.i2t_budget_a2s = 8.0;
  return s;
}

const std::array<ModelSpec, 3>& table() {
  static const std::array<ModelSpec, 3> t{make_st1(), make_hs1(), make_ht1()};
  return t;
}

}  // namespace

const ModelSpec& model_spec(std::string_view model) {
  for (const ModelSpec& s : table())
    if (s.model == model) return s;
  return table()[0];
}

}  // namespace lss::servo
