// The per-model firmware facts (see model_table.hpp): physical figures read from
// the physics data table (models/servo-models.toml), firmware-only figures here.
//
// Provenance of the firmware-only values:
//  - From the protocol page (reference/lss-protocol.txt): origin 0, angular range
//    1800, LED 0, gyre 1, AA/AD 100 (units of 10 °/s²), ID 0, baud 115200, no
//    first position, serial mode, AS/AH ranges.
//  - From DESIGN.md ("What real host software expects"): FPC 5, MMD 1023,
//    firmware 370 features.
//  - ASSUMPTIONS (no public figure found; change here only): AH default 4, AS
//    default 0, QF = 370 and QF1–3 = version, build, hardware revision (370, 0, 0),
//    the I²t budget (A²·s above the table's continuous current) and the 20 ms
//    voltage debounce; QF3's dotted "370.1.4" (the form DESIGN.md's ruling
//    shows); the 10 s current soft-limit time (SCSL/QCSL default).
//  - QM codes: the official Python library's model enumeration (LSS_ModelHighTorque
//    0, LSS_ModelStandard 1, LSS_ModelHighSpeed 2); that QM answers these is an
//    assumption.
#include "emulator/servo/model_table.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "emulator/physics/servo_model.hpp"

namespace lss::servo {
namespace {

/// Firmware-only rows, per model.
struct FirmwareRow {
  std::string_view model;
  std::int32_t firmware_version;
  std::string_view firmware_dotted;     // QF3, assumption
  std::int32_t model_code;              // QM
  double i2t_budget_a2s;                // assumption
  std::int32_t current_soft_limit_ms;   // SCSL default, assumption
};
constexpr FirmwareRow kFirmwareRows[] = {
    {"LSS-ST1", 370, "370.1.4", 1, 6.0, 10'000},
    {"LSS-HS1", 370, "370.1.4", 2, 6.0, 10'000},
    {"LSS-HT1", 370, "370.1.4", 0, 8.0, 10'000},
};

std::int32_t to_i32(double x) { return static_cast<std::int32_t>(std::lround(x)); }

/// The factory value of each parameter row: the table's default, or for rows
/// marked DefaultFrom::Model the model's figure below (one entry per such row).
FactoryValues factory_values(const FirmwareRow& fw, const physics::ServoModel& m) {
  const std::pair<std::size_t, std::int32_t> from_model[] = {
      {param::kMaxSpeed, to_i32(m.default_max_speed_deg_s * 10.0)},
      {param::kCurrentSoftLimit, fw.current_soft_limit_ms},
  };
  FactoryValues f{};
  for (std::size_t i = 0; i < protocol::kParamCount; ++i) {
    const protocol::ParamSpec& p = protocol::kParams[i];
    if (p.from == protocol::DefaultFrom::Table) f[i] = p.factory_default;
    if (p.from != protocol::DefaultFrom::Model) continue;
    const auto* it = std::find_if(std::begin(from_model), std::end(from_model), [&](const auto& e) { return e.first == i; });
    if (it == std::end(from_model))
      throw physics::PhysicsConfigError("model table: no model value for parameter " + std::string(p.key));
    f[i] = it->second;
  }
  return f;
}

ModelSpec make(const FirmwareRow& fw, const physics::ServoModel& m) {
  ModelSpec s;
  s.model = fw.model;
  s.firmware_version = fw.firmware_version;
  s.firmware_detail[0] = fw.firmware_version;
  s.firmware_detail[1] = 0;
  s.firmware_dotted = fw.firmware_dotted;
  s.model_code = fw.model_code;
  s.stall_current_a = m.ref_stall_current_12v_a;
  s.physical_max_speed_ddeg_s = to_i32(m.ref_no_load_speed_12v_rad_s * 180.0 / std::numbers::pi * 10.0);
  s.factory = factory_values(fw, m);
  s.protection.soft_limit_time_us = fw.current_soft_limit_ms * 1000;
  s.protection.case_temp_limit_dc = to_i32(m.max_case_temp_c * 10.0);
  s.protection.voltage_min_mv = to_i32(m.min_voltage_v * 1000.0);
  s.protection.voltage_max_mv = to_i32(m.max_voltage_v * 1000.0);
  s.protection.peak_current_a = m.peak_current_a;
  s.protection.peak_current_time_us = to_i32(m.peak_current_time_s * 1e6);
  s.protection.continuous_current_a = m.continuous_current_a;
  s.protection.i2t_budget_a2s = fw.i2t_budget_a2s;
  s.motor.resistance_ohm = m.r25_ohm;
  s.motor.ke_v_s_rad = m.ke_v_s_rad;
  s.motor.duty_limit = m.duty_limit;
  return s;
}

const std::map<std::string, ModelSpec, std::less<>>& table() {
  static const std::map<std::string, ModelSpec, std::less<>> t = [] {
    std::map<std::string, ModelSpec, std::less<>> out;
    const physics::ServoModelTable& phys = physics::ServoModelTable::builtin();
    for (const FirmwareRow& fw : kFirmwareRows)
      if (const physics::ServoModel* m = phys.find(fw.model)) out.emplace(std::string(fw.model), make(fw, *m));
    if (out.empty()) throw physics::PhysicsConfigError("models/servo-models.toml: no LSS-ST1/HS1/HT1 model");
    return out;
  }();
  return t;
}

}  // namespace

const ModelSpec& model_spec(std::string_view model) {
  const auto& t = table();
  if (auto it = t.find(model); it != t.end()) return it->second;
  if (auto it = t.find(std::string_view("LSS-ST1")); it != t.end()) return it->second;
  return t.begin()->second;
}

}  // namespace lss::servo
