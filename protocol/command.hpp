// The LSS command table's types: one row per command letters (see command_table.cpp).
// Pure: standard library only.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace lss::protocol {

/// What a row of the command table is.
enum class Kind : std::uint8_t {
  Action,    ///< changes the session (D, L, LED, RESET ...); never answered
  Modifier,  ///< follows an action's value (T, S, SD, CH, CL); never a frame of its own
  Query,     ///< answered with one reply frame (Q..., letters echoed)
  Config,    ///< writes EEPROM (C...), some also change the session at once
};

/// Every command of the protocol page and of firmware 368–370 that clients send.
/// One enumerator per distinct meaning; a few rows share one (RESET and RS).
enum class Cmd : std::uint8_t {
  // actions
  Limp, Halt,
  MoveDeg, MoveRel, MovePulse, WheelDeg, WheelRpm,
  OriginOffset, AngularRange, MaxSpeedDeg, MaxSpeedRpm, Led, Gyre,
  AngularStiffness, HoldingStiffness, Acceleration, Deceleration, MotionControl,
  FilterPositionCount, MaxMotorDuty, IPE,
  Reset, Default, Update, Confirm,
  // queries
  QStatus, QPosDeg, QTarget, QPosPulse, QWheelDeg, QWheelRpm, QSpeedPulse,
  QOriginOffset, QAngularRange, QMaxSpeedDeg, QMaxSpeedRpm, QLed, QGyre, QId, QBaud,
  QFirstPos, QModel, QSerial, QFirmware, QVoltage, QTemperature, QCurrent,
  QAngularStiffness, QHoldingStiffness, QAcceleration, QDeceleration, QMotionControl,
  QBlink, QFilterPositionCount, QMaxMotorDuty, QVT, QIPE,
  // configuration
  COriginOffset, CAngularRange, CMaxSpeedDeg, CMaxSpeedRpm, CLed, CGyre, CId, CBaud,
  CFirstPos, CRcMode, CAngularStiffness, CHoldingStiffness, CAcceleration, CDeceleration,
  CMotionControl, CBlink, CFilterPositionCount, CMaxMotorDuty, CIPE,
  Count_
};

/// Modifiers that may follow an action's value, e.g. `#5D1423CH400`.
enum class Mod : std::uint8_t { T, S, SD, CH, CL, Count_ };

/// Bit set of Mod values a row accepts.
using ModMask = std::uint8_t;
constexpr ModMask mod_bit(Mod m) { return static_cast<ModMask>(1u << static_cast<unsigned>(m)); }

/// What a command does with the value that follows its letters.
enum class ValueUse : std::uint8_t {
  None,      ///< no value expected; a value is ignored (documented per row)
  Optional,  ///< may be absent (CFD without a value clears the first position)
  Required,  ///< absent → the frame is ignored, as firmware does
};

/// How an out-of-range value is treated.
enum class RangeRule : std::uint8_t {
  Clamp,   ///< corrected to the nearest end (P: "restricted to end points")
  Ignore,  ///< the frame is ignored
};

/// One row of the command table.
struct CommandSpec {
  std::string_view letters;  ///< upper case, e.g. "QDT"
  Kind kind;
  Cmd cmd;
  ValueUse value_use;
  std::int32_t min;          ///< inclusive value range (when a value is used)
  std::int32_t max;
  RangeRule range_rule;
  std::string_view units;    ///< e.g. "0.1 deg", "ms", "mA", "" for none
  ModMask modifiers;         ///< modifiers this action accepts
  bool changes_session;      ///< config rows: also changes the session value at once
  std::string_view reply;    ///< query rows: the reply's letters (normally == letters)
  std::string_view summary;  ///< one line for --list-commands and the README
};

/// True when a row takes TRUE/FALSE as 1/0 (`#5EMTrue`): a non-query row whose
/// value range is exactly 0..1 (EM, CEM).
constexpr bool accepts_word_value(const CommandSpec& r) {
  return r.kind != Kind::Query && r.value_use != ValueUse::None && r.min == 0 && r.max == 1;
}

/// The whole table, in the order of the protocol page.
std::span<const CommandSpec> command_table();

/// The modifier rows (T, S, SD, CH, CL).
struct ModifierSpec {
  std::string_view letters;
  Mod mod;
  std::int32_t min, max;
  std::string_view units;
  std::string_view summary;
};
std::span<const ModifierSpec> modifier_table();

/// The modifier row with exactly these upper-case letters, or nullptr.
const ModifierSpec* find_modifier(std::string_view letters);

/// The modifier row of m.
const ModifierSpec& modifier_spec(Mod m);

/// Row for exactly these upper-case letters, or nullptr.
const CommandSpec* find_command(std::string_view letters);

/// Longest row whose letters are a prefix of `letters` (upper case), or nullptr.
const CommandSpec* longest_prefix_command(std::string_view letters);

/// The row of a given Cmd (the first, when several rows share it). Cmd::CIPE and
/// Cmd::CMaxMotorDuty deliberately have no row (no evidence clients send them):
/// check has_row() first; for them spec_of returns an unrelated row.
const CommandSpec& spec_of(Cmd cmd);

/// True when some row of the table carries this Cmd.
bool has_row(Cmd cmd);

/// The checks of self_check() on arbitrary rows (tests feed it bad tables).
/// require_every_cmd: every Cmd except the deliberately rowless ones needs a row.
/// Returns "" when fine, else a description of the first problem.
std::string check_table(std::span<const CommandSpec> rows, std::span<const ModifierSpec> mods,
                        bool require_every_cmd);

/// Checks the table: no duplicate letters, no row that can never be reached
/// (shadowed), every Cmd has a row, ranges sane. Returns an empty string when
/// fine, else a description of the first problem. Called at daemon start-up.
std::string_view self_check();

}  // namespace lss::protocol
