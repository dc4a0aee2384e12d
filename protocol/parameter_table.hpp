// THE servo parameter table: one row per stored (EEPROM) or session value of an
// LSS servo — its EEPROM key, whether it has a session value, its range and
// out-of-range rule, its factory default (or where the default comes from), the
// action/config/query letters that set and read it, whether the config command
// also changes the session, and its units.
//
// Why the table lives here, in the pure protocol layer, as plain data: the
// command table (command_table.cpp) generates its rows for plain parameters from
// it at compile time, so the letters and ranges are written once and the
// command table stays the single table of commands. The servo layer
// (emulator/servo/parameter_binding.*) binds the rows to its session array and EEPROM
// image by row index: the generic set/store/query, the EEPROM fix-up, the
// factory image, session-from-EEPROM and the control API's session map all walk
// these rows. Defaults that depend on the servo model or identity are marked so
// and supplied by emulator/servo/model_table.cpp (which checks it covers them).
// Pure: standard library only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "protocol/bauds.hpp"
#include "protocol/command.hpp"

namespace lss::protocol {

/// Where a parameter's factory value comes from.
enum class DefaultFrom : std::uint8_t {
  Table,     ///< ParamSpec::factory_default
  Model,     ///< the servo model's row (emulator/servo/model_table.cpp)
  Identity,  ///< the servo's factory ID / baud (the bus configuration)
  None,      ///< no factory value: the key is absent (first position: DIS)
};

/// A validity rule beyond the range.
enum class ValueCheck : std::uint8_t {
  Range,    ///< min..max only
  NonZero,  ///< min..max and not 0 (gyre: 0 is no direction)
  Baud,     ///< one of kSupportedBauds
};

/// One row of the parameter table.
struct ParamSpec {
  std::string_view key;        ///< EEPROM key, session-map key, config-file key
  std::string_view action;     ///< session setter letters ("" none)
  std::string_view config;     ///< config (store) letters ("" none)
  std::string_view query;      ///< query letters ("" none, or a hand-written query)
  std::int32_t min, max;       ///< valid range, inclusive
  RangeRule rule;              ///< out-of-range command value: clamped or ignored
  std::int32_t factory_default;  ///< when from == Table
  DefaultFrom from;
  bool session;                ///< has a session value (else EEPROM only, read at power-on)
  bool config_changes_session; ///< the config command also changes the session at once
  ValueCheck check;
  ValueUse config_value;       ///< Optional: a config command without a value stores the session value
  std::string_view units;
  std::string_view summary;    ///< one line for --list-commands and the docs
  /// false: a session value only, never in EEPROM (no config form, no EEPROM
  /// key): power-on and RESET set it to factory_default (the broadcast slots).
  bool stored = true;
};

/// True when v is a valid value of the row (range and check).
constexpr bool param_value_ok(const ParamSpec& p, std::int64_t v) {
  if (v < p.min || v > p.max) return false;
  if (p.check == ValueCheck::NonZero && v == 0) return false;
  if (p.check == ValueCheck::Baud && !is_supported_baud(v)) return false;
  return true;
}

namespace param_detail {
inline constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
inline constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
constexpr ParamSpec row(std::string_view key, std::string_view action, std::string_view config,
                        std::string_view query, std::int32_t min, std::int32_t max, RangeRule rule,
                        std::int32_t def, std::string_view units, std::string_view summary,
                        DefaultFrom from = DefaultFrom::Table, ValueCheck check = ValueCheck::Range,
                        bool session = true, bool config_changes_session = true,
                        ValueUse config_value = ValueUse::Required) {
  return {key, action, config, query, min, max, rule, def, from, session, config_changes_session, check,
          config_value, units, summary};
}
/// A session value that is never stored (ParamSpec::stored false): set by an
/// action, read by a query, back to `def` at power-on and RESET.
constexpr ParamSpec session_only(std::string_view key, std::string_view action, std::string_view query,
                                 std::int32_t min, std::int32_t max, std::int32_t def, std::string_view units,
                                 std::string_view summary) {
  ParamSpec p = row(key, action, "", query, min, max, RangeRule::Ignore, def, units, summary);
  p.config_changes_session = false;
  p.stored = false;
  return p;
}
}  // namespace param_detail

// clang-format off
/// The rows. Letters left empty are hand-written commands of command_table.cpp
/// (QID, QB, QSD/QSR, SR/CSR, CFD/QFD, CRC): they have behaviour beyond a value.
inline constexpr std::array kParams = [] {
  using namespace param_detail;
  constexpr RangeRule kClamp = RangeRule::Clamp, kIgnore = RangeRule::Ignore;
  return std::array{
    row("id", "", "CID", "", 0, 250, kIgnore, 0, "id 0-250",
        "ID (CID: after RESET; QID answers it)", DefaultFrom::Identity, ValueCheck::Range, true, false),
    row("baud", "", "CB", "", 9600, 921600, kIgnore, 115200, "bit/s",
        "Baud (CB: after RESET, exact rates only; QB reports it at once)", DefaultFrom::Identity,
        ValueCheck::Baud, true, false),
    row("origin_ddeg", "O", "CO", "QO", -3600, 3600, kIgnore, 0, "0.1 deg", "Origin offset"),
    row("angular_range_ddeg", "AR", "CAR", "QAR", 1, 3600, kClamp, 1800, "0.1 deg",
        "Angular range (P and RC mode)"),
    row("max_speed_ddeg_s", "SD", "CSD", "", 0, 36000, kClamp, 0, "0.1 deg/s",
        "Maximum speed (SD and SR set one quantity; QSD/QSR read it)", DefaultFrom::Model),
    row("led", "LED", "CLED", "QLED", 0, 7, kIgnore, 0, "colour 0-7", "LED colour (0 off, 1 red ... 7 white)"),
    row("gyre", "G", "CG", "QG", -1, 1, kIgnore, 1, "1 CW / -1 CCW", "Gyre (rotation direction)",
        DefaultFrom::Table, ValueCheck::NonZero),
    row("angular_stiffness", "AS", "CAS", "QAS", -10, 10, kIgnore, 0, "",
        "Angular stiffness (CAS without a value stores the session value)", DefaultFrom::Table,
        ValueCheck::Range, true, true, ValueUse::Optional),
    row("holding_stiffness", "AH", "CAH", "QAH", -10, 10, kIgnore, 4, "", "Angular holding stiffness"),
    row("acceleration", "AA", "CAA", "QAA", 0, 100, kClamp, 100, "10 deg/s^2",
        "Angular acceleration (0: no ramp, as hard as the motor can)"),
    row("deceleration", "AD", "CAD", "QAD", 0, 100, kClamp, 100, "10 deg/s^2",
        "Angular deceleration (0: no ramp, as hard as the motor can)"),
    row("motion_control", "EM", "CEM", "QEM", 0, 1, kIgnore, 1, "0/1",
        "Motion controller on (1) / off (0); EMTrue/EMFalse accepted"),
    row("blink", "", "CLB", "QLB", 0, 63, kIgnore, 0, "mask 0-63", "LED blinking mask"),
    row("filter_position_count", "FPC", "CFPC", "QFPC", 0, 255, kIgnore, 5, "samples",
        "Position filter count (fw 368+)"),
    row("max_motor_duty", "MMD", "", "QMMD", 0, 1023, kClamp, 1023, "duty /1023",
        "Maximum motor duty (fw 368+; no config form exists: stored only by a config file)"),
    row("ipe", "IPE", "", "QIPE", kMin, kMax, kIgnore, 0, "",
        "IPE (fw 370; effect undocumented: value kept; no config form exists)"),
    row("limits_enabled", "", "CLE", "QLE", 0, 1, kIgnore, 0, "0/1",
        "Position limits on (1): targets held inside [LN, LP]; outside reports status 7 and is driven back"),
    row("limit_positive_ddeg", "", "CLP", "QLP", 0, 1800, kClamp, 1800, "0.1 deg", "Positive travel limit (user frame)"),
    row("limit_negative_ddeg", "", "CLN", "QLN", -1800, 0, kClamp, -1800, "0.1 deg", "Negative travel limit (user frame)"),
    row("holding_deadband_ddeg", "", "CHD", "QHD", 0, 900, kClamp, 0, "0.1 deg",
        "Holding deadband: within +-HD of the target the holding controller applies no correction"),
    row("torque_max_permille", "", "CGM", "QTQM", 0, 1000, kClamp, 1000, "per mille of stall torque",
        "Torque maximum (1000: no limit): the motor current is clamped to it"),
    row("current_soft_limit_ms", "", "SCSL", "QCSL", 1, 60000, kClamp, 0, "ms",
        "Current soft-limit time: above the continuous current this long trips safe mode 1", DefaultFrom::Model),
    row("cpo", "", "CPO", "QPO", 0, 1, kIgnore, 0, "0/1", "CPO (stored and reported; no effect: nothing public describes it)"),
    row("y", "", "Y", "QY", 0, 1, kIgnore, 0, "0/1", "Y (stored and reported; no effect: nothing public describes it)"),
    row("rc_mode", "", "", "", 0, 2, kIgnore, 0, "mode", "Operating mode after RESET: 0 serial, 1 RC position, 2 RC wheel (CRC)",
        DefaultFrom::Table, ValueCheck::Range, false, false),
    row("first_position_ddeg", "", "", "", -1800, 1800, kClamp, 0, "0.1 deg",
        "First position at power-on; absent: none (CFD/QFD)", DefaultFrom::None, ValueCheck::Range, false, false),
    // Broadcast slots (beta firmware; DESIGN.md "Newer firmware", docs/protocol-notes.md "Broadcast slots"):
    // session values only, cleared by power-off and RESET. The bus reads them to lay out the answers.
    session_only("broadcast_slot_count", "SLOTCOUNT", "QSLOTCOUNT", 0, 254, 0, "slots",
                 "Broadcast slots in a broadcast query's answer (0: slots off); session only"),
    session_only("broadcast_slot", "SLOT", "QSLOT", -1, 253, -1, "slot",
                 "This servo's broadcast slot, 0..SLOTCOUNT-1 (-1: none); session only"),
  };
}();
// clang-format on

/// Number of parameter rows.
inline constexpr std::size_t kParamCount = kParams.size();

/// Index of the row with this key. Use it in constant expressions (constexpr
/// names): a key without a row is then a compile error.
constexpr std::size_t param_index(std::string_view key) {
  for (std::size_t i = 0; i < kParams.size(); ++i)
    if (kParams[i].key == key) return i;
  throw "no parameter row with this key";
}

/// Row index of a key at run time, or kParamCount.
constexpr std::size_t find_param(std::string_view key) {
  for (std::size_t i = 0; i < kParams.size(); ++i)
    if (kParams[i].key == key) return i;
  return kParamCount;
}

/// Consistency of the parameter table (unique keys, defaults valid, flags sane);
/// "" when fine. Part of self_check().
std::string check_parameters();

}  // namespace lss::protocol
