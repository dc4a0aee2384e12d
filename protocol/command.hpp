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

/// Every command with behaviour of its own (moves, queries derived from the
/// sensors, RESET ...), one enumerator per distinct meaning; a few rows share one
/// (RESET and RS). Every plain parameter command (set, store or read one value of
/// protocol/parameter_table.hpp) is Cmd::Parameter, its row naming the parameter.
enum class Cmd : std::uint8_t {
  // actions
  Limp, Halt,
  MoveDeg, MoveRel, MovePulse, WheelDeg, WheelRpm, RawDutyMove, MaxSpeedRpm,
  Reset, Default, Update, Confirm,
  // queries
  QStatus, QPosDeg, QTarget, QPosPulse, QWheelDeg, QWheelRpm, QSpeedPulse,
  QMaxSpeedDeg, QMaxSpeedRpm, QId, QBaud,
  QFirstPos, QModel, QSerial, QFirmware, QVoltage, QTemperature, QCurrent, QVT,
  QMotorDuty, QModelCode, QCommandReply,
  // configuration
  CMaxSpeedRpm, CFirstPos, CRcMode,
  // set (action), store (config) or read (query) one parameter: CommandSpec::param
  Parameter,
  Count_
};

/// CommandSpec::param of a row that is not a parameter command.
inline constexpr std::int16_t kNoParam = -1;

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
  std::int16_t param = kNoParam;  ///< Cmd::Parameter rows: index into protocol::kParams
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

/// The row of a given Cmd (the first, when several rows share it; for
/// Cmd::Parameter, the first parameter row).
const CommandSpec& spec_of(Cmd cmd);

/// True when some row of the table carries this Cmd.
bool has_row(Cmd cmd);

/// The checks of self_check() on arbitrary rows (tests feed it bad tables).
/// require_every_cmd: every Cmd needs a row.
/// Returns "" when fine, else a description of the first problem.
std::string check_table(std::span<const CommandSpec> rows, std::span<const ModifierSpec> mods,
                        bool require_every_cmd);

/// Checks the table: no duplicate letters, no row that can never be reached
/// (shadowed), every Cmd has a row, ranges sane, and the parameter table's
/// check_parameters(). Returns an empty string when
/// fine, else a description of the first problem. Called at daemon start-up.
std::string_view self_check();

}  // namespace lss::protocol
