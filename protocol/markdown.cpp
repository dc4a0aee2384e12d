// Renders the command table and the parameter table as Markdown; everything
// comes from the rows.
#include "protocol/markdown.hpp"

#include <limits>

#include "protocol/command.hpp"
#include "protocol/parameter_table.hpp"

namespace lss::protocol {
namespace {

std::string_view kind_name(Kind k) {
  switch (k) {
    case Kind::Action: return "action";
    case Kind::Modifier: return "modifier";
    case Kind::Query: return "query";
    case Kind::Config: return "config";
  }
  return "?";
}

std::string bound(std::int32_t v) {
  if (v == std::numeric_limits<std::int32_t>::min()) return "int32 min";
  if (v == std::numeric_limits<std::int32_t>::max()) return "int32 max";
  return std::to_string(v);
}

std::string value_rule(const CommandSpec& r) {
  if (r.value_use == ValueUse::None) return "none (a value is ignored)";
  std::string s = r.value_use == ValueUse::Optional ? "optional " : "";
  if (r.kind == Kind::Query) return s + "modifier " + bound(r.min) + ".." + bound(r.max) + ", else silence";
  if (r.min == std::numeric_limits<std::int32_t>::min() && r.max == std::numeric_limits<std::int32_t>::max())
    return s + "any int32";
  s += bound(r.min) + ".." + bound(r.max);
  s += r.range_rule == RangeRule::Clamp ? ", clamped" : ", else ignored";
  return s;
}

std::string modifiers(ModMask mask) {
  std::string s;
  for (const ModifierSpec& m : modifier_table()) {
    if ((mask & mod_bit(m.mod)) == 0) continue;
    if (!s.empty()) s += ", ";
    s += m.letters;
  }
  return s;
}

std::string session(const CommandSpec& r) {
  switch (r.kind) {
    case Kind::Action: return "session";
    case Kind::Query: return "reply `*<id>" + std::string(r.reply) + "…`";
    case Kind::Config: return r.changes_session ? "EEPROM + session" : "EEPROM (after RESET)";
    case Kind::Modifier: return "";
  }
  return "";
}

std::string factory(const ParamSpec& p) {
  switch (p.from) {
    case DefaultFrom::Table: return std::to_string(p.factory_default);
    case DefaultFrom::Model: return "per model (models/servo-models.toml)";
    case DefaultFrom::Identity: return "the bus configuration's";
    case DefaultFrom::None: return "absent";
  }
  return "";
}

std::string letters(std::string_view l) { return l.empty() ? "" : "`" + std::string(l) + "`"; }

std::string parameters_markdown() {
  std::string out;
  out += "\nServo parameters (EEPROM keys; the `eeprom` table of a config file and the control API's ";
  out += "`session`/`eeprom` objects use them; rows marked session only have no EEPROM key):\n\n";
  out += "| key | range | out of range | factory | action | config | query | config also sets the session | units | summary |\n";
  out += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const ParamSpec& p : kParams) {
    const std::string range = p.check == ValueCheck::Baud ? "the supported bauds" : bound(p.min) + ".." + bound(p.max);
    const std::string extra = p.check == ValueCheck::NonZero ? ", not 0" : "";
    const std::string session = p.config.empty() ? "" : p.config_changes_session ? "yes" : "after RESET";
    out += "| `" + std::string(p.key) + "` | " + range + extra + " | " +
           (p.rule == RangeRule::Clamp ? "clamped" : "ignored") + " | " + factory(p) + " | " + letters(p.action) +
           " | " + letters(p.config) + " | " + letters(p.query) + " | " + session + " | " + std::string(p.units) +
           " | " + std::string(p.summary) + " |\n";
  }
  return out;
}

}  // namespace

std::string command_table_markdown() {
  std::string out;
  out += "| letters | kind | value | units | modifiers | effect | summary |\n";
  out += "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const CommandSpec& r : command_table()) {
    out += "| `" + std::string(r.letters) + "` | " + std::string(kind_name(r.kind)) + " | " + value_rule(r) +
           " | " + std::string(r.units) + " | " + modifiers(r.modifiers) + " | " + session(r) + " | " +
           std::string(r.summary) + " |\n";
  }
  out += "\nModifiers (follow an action's value, e.g. `#5D1423CH400`):\n\n";
  out += "| letters | kind | value | units | summary |\n| --- | --- | --- | --- | --- |\n";
  for (const ModifierSpec& m : modifier_table())
    out += "| `" + std::string(m.letters) + "` | modifier | " + bound(m.min) + ".." + bound(m.max) +
           ", else the frame is ignored | " + std::string(m.units) + " | " + std::string(m.summary) + " |\n";
  out += parameters_markdown();
  return out;
}

}  // namespace lss::protocol
