// The ONE LSS command table: a row per command letters of the protocol page
// (regular and advanced tables, every Q… and C… form, RESET/RS, DEFAULT,
// UPDATE, CONFIRM) plus the firmware 368–370 commands real clients send.
// Sources: reference/lss-protocol.txt (the page), DESIGN.md (rulings), and the
// letters sent by the official Arduino/Python libraries and the ROS 2 bus
// library (read, not copied). Rows with behaviour are written here; the rows of
// plain parameters (set/store/read one value) are generated at compile time from
// the parameter table (protocol/parameter_table.hpp), which holds their letters and
// ranges. Lookup, the self-check and --list-commands all come from the
// resulting rows. Pure: standard library only.
#include <algorithm>
#include <array>
#include <limits>
#include <string>

#include "protocol/command.hpp"
#include "protocol/command_index.hpp"
#include "protocol/parameter_table.hpp"

namespace lss::protocol {
namespace {

constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();

constexpr ModMask kNoMods = 0;
constexpr ModMask kPosMods = mod_bit(Mod::T) | mod_bit(Mod::SD) | mod_bit(Mod::CH) | mod_bit(Mod::CL);
constexpr ModMask kPulseMods = mod_bit(Mod::T) | mod_bit(Mod::S);
constexpr ModMask kWheelMods = mod_bit(Mod::CH) | mod_bit(Mod::CL);

constexpr CommandSpec act(std::string_view letters, Cmd cmd, ValueUse use, std::int32_t min,
                          std::int32_t max, RangeRule rule, std::string_view units, ModMask mods,
                          std::string_view summary) {
  return {letters, Kind::Action, cmd, use, min, max, rule, units, mods, false, {}, summary};
}
// Queries: the value is the query's numeric modifier (0 session, 1 EEPROM,
// 2 instantaneous, 3 target); out of range → ignored (silence).
constexpr CommandSpec qry(std::string_view letters, Cmd cmd, std::string_view units,
                          std::string_view summary, std::int32_t max_modifier = 3,
                          ValueUse use = ValueUse::Optional) {
  return {letters, Kind::Query, cmd, use, 0, max_modifier, RangeRule::Ignore, units, kNoMods, false,
          letters, summary};
}
constexpr CommandSpec cfg(std::string_view letters, Cmd cmd, ValueUse use, std::int32_t min,
                          std::int32_t max, RangeRule rule, std::string_view units, bool session,
                          std::string_view summary) {
  return {letters, Kind::Config, cmd, use, min, max, rule, units, kNoMods, session, {}, summary};
}

constexpr ValueUse kNone = ValueUse::None;
constexpr ValueUse kOpt = ValueUse::Optional;
constexpr ValueUse kReq = ValueUse::Required;
constexpr RangeRule kClamp = RangeRule::Clamp;
constexpr RangeRule kIgnore = RangeRule::Ignore;

// The range of a parameter row, for the hand-written rows that read it.
constexpr const ParamSpec& param(std::string_view key) { return kParams[param_index(key)]; }

// clang-format off
// Rows with behaviour of their own. Plain parameter commands (O, CO, QO, LED ...)
// are generated from protocol/parameter_table.hpp below; only what a parameter row
// cannot say is written here.
constexpr std::array kOwnRows = {
  // ---- actions (page: Regular #1–#15, #28–#30; Advanced A1–A5; firmware 368–370)
  act("L",       Cmd::Limp,  kNone, 0, 0, kIgnore, "", kNoMods, "Limp: motor unpowered, horn free"),
  act("H",       Cmd::Halt,  kNone, 0, 0, kIgnore, "", kNoMods, "Halt & hold the present position"),
  act("D",       Cmd::MoveDeg, kReq, kMin, kMax, kIgnore, "0.1 deg", kPosMods, "Move to a (virtual, multi-turn) position"),
  act("PD",      Cmd::MoveDeg, kReq, kMin, kMax, kIgnore, "0.1 deg", kPosMods, "Alias of D: the page's first example is #5PD1443 (144.3 deg)"),
  act("MD",      Cmd::MoveRel, kReq, kMin, kMax, kIgnore, "0.1 deg", kPosMods, "Move relative to the present position"),
  act("P",       Cmd::MovePulse, kReq, 500, 2500, kClamp, "us", kPulseMods, "Move to an RC pulse position (SSC-32 style), clamped to 500..2500"),
  act("WD",      Cmd::WheelDeg, kReq, kMin, kMax, kIgnore, "0.1 deg/s", kWheelMods, "Wheel mode at a speed in tenths of deg/s"),
  act("WR",      Cmd::WheelRpm, kReq, kMin, kMax, kIgnore, "rpm", kWheelMods, "Wheel mode at a speed in rpm"),
  act("RDM",     Cmd::RawDutyMove, kReq, -1000, 1000, kClamp, "0.1 %", kNoMods, "Raw duty move: open loop at this signed duty until the next motion command (fw 370+)"),
  act("SR",      Cmd::MaxSpeedRpm, kReq, 0, 600, kClamp, "rpm", kNoMods, "Maximum speed for the session in rpm (the SD quantity)"),
  act("RESET",   Cmd::Reset, kNone, 0, 0, kIgnore, "", kNoMods, "Soft reset: deaf ~1.25 s, session restored from EEPROM"),
  act("RS",      Cmd::Reset, kNone, 0, 0, kIgnore, "", kNoMods, "Soft reset (short form of RESET)"),
  act("DEFAULT", Cmd::Default, kNone, 0, 0, kIgnore, "", kNoMods, "Arm a factory-default restore; needs CONFIRM next"),
  act("UPDATE",  Cmd::Update, kNone, 0, 0, kIgnore, "", kNoMods, "Arm firmware-update mode; needs CONFIRM next"),
  act("CONFIRM", Cmd::Confirm, kNone, 0, 0, kIgnore, "", kNoMods, "Confirm a pending DEFAULT or UPDATE (then RESET)"),
  // ---- queries
  qry("Q",    Cmd::QStatus, "status 0-10", "Status (Q1: safe-mode reason 0-3)", 1),
  qry("QD",   Cmd::QPosDeg, "0.1 deg", "Position (QD0 session .. QD3; virtual multi-turn)"),
  qry("QDT",  Cmd::QTarget, "0.1 deg", "Target position; no value when there is no target", 0),
  qry("QP",   Cmd::QPosPulse, "us", "Position as an RC pulse (-500/-2500 out of range)"),
  qry("QWD",  Cmd::QWheelDeg, "0.1 deg/s", "Wheel speed in tenths of deg/s"),
  qry("QWR",  Cmd::QWheelRpm, "rpm", "Wheel speed in rpm"),
  qry("QS",   Cmd::QSpeedPulse, "us/s", "Speed in pulse units"),
  qry("QSD",  Cmd::QMaxSpeedDeg, "0.1 deg/s", "Max speed: 0 session, 1 EEPROM, 2 instantaneous, 3 target travel"),
  qry("QSR",  Cmd::QMaxSpeedRpm, "rpm", "Max speed in rpm: 0 session, 1 EEPROM, 2 instantaneous, 3 target travel"),
  qry("QID",  Cmd::QId, "id", "ID; `QID<n>` = delayed reply (about 200 us + id x n us) for bus scans", 10000),
  qry("QB",   Cmd::QBaud, "bit/s", "Baud rate (reports a CB value before the RESET)"),
  qry("QFD",  Cmd::QFirstPos, "0.1 deg", "First position, or DIS when none is stored"),
  qry("QMS",  Cmd::QModel, "string", "Model string: LSS-ST1, LSS-HS1, LSS-HT1"),
  qry("QN",   Cmd::QSerial, "integer", "Serial number"),
  qry("QF",   Cmd::QFirmware, "integer", "Firmware version; QF1/QF2 integers, QF3 dotted (370.1.4)"),
  qry("QV",   Cmd::QVoltage, "mV", "Supply voltage"),
  qry("QT",   Cmd::QTemperature, "0.1 degC", "Internal temperature"),
  qry("QC",   Cmd::QCurrent, "mA", "Motor current"),
  qry("QVT",  Cmd::QVT, "", "QVT (fw 368+; reported value, meaning undocumented)"),
  qry("QMD",  Cmd::QMotorDuty, "0.1 %", "Motor duty applied now, signed (RDM reports its duty)"),
  qry("QM",   Cmd::QModelCode, "code", "Model code: 0 LSS-HT1, 1 LSS-ST1, 2 LSS-HS1"),
  qry("QCR",  Cmd::QCommandReply, "0/1", "Command replies: always 0 (actions are never acknowledged)"),
  // ---- configuration (EEPROM)
  cfg("CSR",  Cmd::CMaxSpeedRpm, kReq, 0, 600, kClamp, "rpm", true, "Store the maximum speed in rpm (the CSD quantity)"),
  cfg("CFD",  Cmd::CFirstPos, kOpt, param("first_position_ddeg").min, param("first_position_ddeg").max,
      param("first_position_ddeg").rule, "0.1 deg", false, "Store the first position; no value clears it"),
  cfg("CRC",  Cmd::CRcMode, kOpt, kMin, kMax, kIgnore, "mode", false, "RC mode after RESET: 1 position, 2 wheel, other/no value serial"),
};
// clang-format on

constexpr std::size_t count_param_rows() {
  std::size_t n = 0;
  for (const ParamSpec& p : kParams) n += !p.action.empty() + !p.config.empty() + !p.query.empty();
  return n;
}

/// The command row of one form of parameter row p (letters non-empty).
constexpr CommandSpec param_row(const ParamSpec& p, std::size_t index, Kind kind) {
  const auto i = static_cast<std::int16_t>(index);
  switch (kind) {
    case Kind::Action:
      return {p.action, kind, Cmd::Parameter, kReq, p.min, p.max, p.rule, p.units, kNoMods, false, {}, p.summary, i};
    case Kind::Query:  // the value is the query's modifier: 1 EEPROM, else session
      return {p.query, kind, Cmd::Parameter, kOpt, 0, 3, kIgnore, p.units, kNoMods, false, p.query, p.summary, i};
    case Kind::Config:
    case Kind::Modifier:
      break;
  }
  return {p.config, Kind::Config, Cmd::Parameter, p.config_value, p.min, p.max, p.rule, p.units, kNoMods,
          p.config_changes_session && p.session, {}, p.summary, i};
}

constexpr std::string_view letters_of(const ParamSpec& p, Kind kind) {
  return kind == Kind::Action ? p.action : kind == Kind::Query ? p.query : p.config;
}

/// The whole table: per kind (actions, queries, configuration), the own rows
/// then the parameter rows.
constexpr auto kRows = [] {
  std::array<CommandSpec, kOwnRows.size() + count_param_rows()> out{};
  std::size_t n = 0;
  for (Kind kind : {Kind::Action, Kind::Query, Kind::Config}) {
    for (const CommandSpec& r : kOwnRows)
      if (r.kind == kind) out[n++] = r;
    for (std::size_t i = 0; i < kParams.size(); ++i)
      if (!letters_of(kParams[i], kind).empty()) out[n++] = param_row(kParams[i], i, kind);
  }
  return out;
}();

constexpr std::array kModifiers = {
  ModifierSpec{"T",  Mod::T,  0, kMax, "ms", "Timed move (P, D, MD)"},
  ModifierSpec{"S",  Mod::S,  0, kMax, "us/s", "Speed in pulse units (P only)"},
  ModifierSpec{"SD", Mod::SD, 0, kMax, "deg/s", "Speed in deg/s (D, MD), as the page says"},
  ModifierSpec{"CH", Mod::CH, 0, kMax, "mA", "Current halt & hold (D, MD, WD, WR)"},
  ModifierSpec{"CL", Mod::CL, 0, kMax, "mA", "Current limp (D, MD, WD, WR)"},
};
// clang-format on

struct Index {
  std::array<std::uint64_t, kRows.size()> keys{};
  std::array<const CommandSpec*, kRows.size()> rows{};
  std::array<const CommandSpec*, static_cast<std::size_t>(Cmd::Count_)> by_cmd{};
};

const Index& index() {
  static const Index idx = [] {
    Index i;
    std::array<std::size_t, kRows.size()> order{};
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [](std::size_t a, std::size_t b) {
      return letters_key(kRows[a].letters) < letters_key(kRows[b].letters);
    });
    for (std::size_t k = 0; k < order.size(); ++k) {
      i.keys[k] = letters_key(kRows[order[k]].letters);
      i.rows[k] = &kRows[order[k]];
    }
    for (const CommandSpec& r : kRows) {
      auto& slot = i.by_cmd[static_cast<std::size_t>(r.cmd)];
      if (slot == nullptr) slot = &r;
    }
    return i;
  }();
  return idx;
}

bool valid_letters(std::string_view s) {
  if (s.empty() || s.size() > kMaxLetters) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 'A' && c <= 'Z'; });
}

bool is_word_prefix(std::string_view rest) {
  constexpr std::string_view kTrue = "TRUE", kFalse = "FALSE";
  return !rest.empty() && (kTrue.starts_with(rest) || kFalse.starts_with(rest));
}

}  // namespace

std::span<const CommandSpec> command_table() { return kRows; }
std::span<const ModifierSpec> modifier_table() { return kModifiers; }

std::uint64_t letters_key(std::string_view upper) {
  if (upper.empty() || upper.size() > kMaxLetters) return 0;
  std::uint64_t key = 0;
  for (char c : upper) {
    if (c < 'A' || c > 'Z') return 0;
    key = key_append(key, c);
  }
  return key;
}

const CommandSpec* find_command_key(std::uint64_t key) {
  if (key == 0) return nullptr;
  const Index& idx = index();
  const auto* it = std::lower_bound(idx.keys.begin(), idx.keys.end(), key);
  if (it == idx.keys.end() || *it != key) return nullptr;
  return idx.rows[static_cast<std::size_t>(it - idx.keys.begin())];
}

const CommandSpec* find_command(std::string_view letters) { return find_command_key(letters_key(letters)); }

const CommandSpec* longest_prefix_command(std::string_view letters) {
  for (std::size_t n = std::min(letters.size(), kMaxLetters); n > 0; --n)
    if (const CommandSpec* s = find_command(letters.substr(0, n))) return s;
  return nullptr;
}

const ModifierSpec* find_modifier(std::string_view letters) {
  for (const ModifierSpec& m : kModifiers)
    if (m.letters == letters) return &m;
  return nullptr;
}

const ModifierSpec& modifier_spec(Mod m) { return kModifiers[static_cast<std::size_t>(m)]; }

const CommandSpec& spec_of(Cmd cmd) {
  const CommandSpec* s = cmd < Cmd::Count_ ? index().by_cmd[static_cast<std::size_t>(cmd)] : nullptr;
  // Every Cmd has a row (self_check); an out-of-range Cmd is the caller's bug.
  return s != nullptr ? *s : kRows.front();
}

bool has_row(Cmd cmd) {
  return cmd < Cmd::Count_ && index().by_cmd[static_cast<std::size_t>(cmd)] != nullptr;
}

std::string check_table(std::span<const CommandSpec> rows, std::span<const ModifierSpec> mods,
                        bool require_every_cmd) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CommandSpec& r = rows[i];
    const std::string name = "row '" + std::string(r.letters) + "'";
    if (!valid_letters(r.letters)) return name + ": letters must be 1-" + std::to_string(kMaxLetters) + " upper-case A-Z";
    if (r.kind == Kind::Modifier) return name + ": modifiers belong in modifier_table()";
    if (r.min > r.max) return name + ": min > max";
    if (r.cmd >= Cmd::Count_) return name + ": bad Cmd";
    if (r.kind == Kind::Query && r.reply.empty()) return name + ": a query needs reply letters";
    if (r.kind != Kind::Query && !r.reply.empty()) return name + ": only queries have reply letters";
    if (r.kind != Kind::Action && r.modifiers != 0) return name + ": only actions take modifiers";
    if (r.kind != Kind::Config && r.changes_session) return name + ": changes_session is for config rows";
    if (r.modifiers >= (1u << static_cast<unsigned>(Mod::Count_))) return name + ": unknown modifier bit";
    if (r.summary.empty()) return name + ": no summary";
    for (std::size_t j = 0; j < rows.size(); ++j) {
      if (j == i) continue;
      const CommandSpec& o = rows[j];
      if (j > i && o.letters == r.letters) return name + ": duplicate letters";
      // `o` shadows `r`: r takes a value and o's letters are r's letters followed
      // by the start of TRUE/FALSE, so `#1EMTRUE` would no longer reach r.
      if (accepts_word_value(r) && o.letters.size() > r.letters.size() &&
          o.letters.starts_with(r.letters) && is_word_prefix(o.letters.substr(r.letters.size())))
        return "row '" + std::string(o.letters) + "' shadows " + name + "'s TRUE/FALSE value";
    }
    for (const ModifierSpec& m : mods) {
      if (m.letters == r.letters && r.kind != Kind::Action)
        return name + ": a non-action row cannot use a modifier's letters";
      // `#5D100<row>\r` must not be mistaken for a modifier of D and dropped:
      // a row that is a prefix of a modifier must need a value.
      if (m.letters.starts_with(r.letters) && r.value_use != ValueUse::Required)
        return name + ": a prefix of modifier " + std::string(m.letters) + " must require a value";
    }
  }
  for (std::size_t i = 0; i < mods.size(); ++i) {
    if (!valid_letters(mods[i].letters)) return "modifier '" + std::string(mods[i].letters) + "': bad letters";
    if (mods[i].min > mods[i].max) return "modifier '" + std::string(mods[i].letters) + "': min > max";
    if (static_cast<std::size_t>(mods[i].mod) != i) return "modifier table out of Mod order";
    for (std::size_t j = i + 1; j < mods.size(); ++j)
      if (mods[i].letters == mods[j].letters) return "modifier '" + std::string(mods[i].letters) + "': duplicate";
  }
  if (require_every_cmd) {
    for (unsigned c = 0; c < static_cast<unsigned>(Cmd::Count_); ++c) {
      const Cmd cmd = static_cast<Cmd>(c);
      bool found = false;
      for (const CommandSpec& r : rows) found = found || r.cmd == cmd;
      if (!found) return "Cmd #" + std::to_string(c) + " has no row";
    }
  }
  return {};
}

std::string check_parameters() {
  for (std::size_t i = 0; i < kParams.size(); ++i) {
    const ParamSpec& p = kParams[i];
    const std::string name = "parameter '" + std::string(p.key) + "'";
    if (p.key.empty()) return "a parameter without a key";
    for (std::size_t j = i + 1; j < kParams.size(); ++j)
      if (kParams[j].key == p.key) return name + ": duplicate key";
    if (p.min > p.max) return name + ": min > max";
    if (p.from == DefaultFrom::Table && !param_value_ok(p, p.factory_default)) return name + ": invalid default";
    if (!p.session && (!p.action.empty() || p.config_changes_session)) return name + ": no session value to set";
    if (!p.stored && (!p.session || !p.config.empty() || p.from != DefaultFrom::Table))
      return name + ": a session-only value needs a session value, no config form and a table default";
    if (p.summary.empty()) return name + ": no summary";
  }
  return {};
}

std::string_view self_check() {
  static const std::string result = [] {
    std::string r = check_parameters();
    return r.empty() ? check_table(kRows, kModifiers, true) : r;
  }();
  return result;
}

}  // namespace lss::protocol
