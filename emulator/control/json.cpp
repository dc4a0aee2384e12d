// JSON mapping and validation of the control API (see json.hpp). Every limit
// comes from the bus layer: the fault-kind table (bus/faults.hpp) and the
// environment's ranges (bus/limits.hpp); this file only maps JSON to them.
#include "emulator/control/json.hpp"
#include "protocol/printable.hpp"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace lss::control {
namespace {

using bus::FaultKind;

constexpr std::size_t kMaxDepth = 16;

std::string in_quotes(std::string_view field) { return "'" + escape_for_log(field) + "'"; }

[[noreturn]] void fail(std::string_view field, const std::string& what) {
  throw RequestError(std::string(field), field_message(field, what));
}

const Json& require_object(const Json& body) {
  if (!body.is_object()) throw RequestError("", "the body must be a JSON object");
  return body;
}

/// A JSON number of the right type (range checks are the caller's, from the tables).
double number_field(const Json& v, std::string_view field, bool integer) {
  if (!v.is_number()) fail(field, integer ? "must be an integer" : "must be a number");
  double d = v.get<double>();
  if (!std::isfinite(d)) fail(field, "must be finite");
  if (integer && (v.is_number_float() && std::floor(d) != d)) fail(field, "must be an integer");
  return d;
}

/// number_field within a table's limits; a refusal becomes a RequestError naming the field.
double param_field(const Json& v, const bus::FaultParam& p, std::uint32_t bus_baud) {
  const double d = number_field(v, p.name, p.integer);
  try {
    bus::check_fault_param(p, d, bus_baud);
  } catch (const bus::FieldError& e) {
    fail(e.field(), e.reason());
  }
  return d;
}

std::int32_t env_field(const Json& v, const bus::IntRange& range) {
  const double d = number_field(v, range.name, true);
  try {
    bus::check_range(range, d);
  } catch (const bus::FieldError& e) {
    fail(e.field(), e.reason());
  }
  return static_cast<std::int32_t>(d);
}

std::string kind_names() {
  std::string out;
  for (const auto& k : bus::fault_kinds()) out += (out.empty() ? "" : ", ") + std::string(k.name);
  return out;
}

bool listed(std::span<const std::string_view> names, std::string_view name) {
  for (auto n : names)
    if (n == name) return true;
  return false;
}

}  // namespace

Json parse_body(std::string_view text) {
  // Bound the nesting before parsing, so no input can exhaust the stack.
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '{' || c == '[') {
      if (++depth > kMaxDepth) throw RequestError("", "the body nests deeper than " + std::to_string(kMaxDepth) + " levels");
    } else if ((c == '}' || c == ']') && depth > 0) --depth;
  }
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) throw RequestError("", "the body is empty (a JSON object is expected)");
  Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw RequestError("", "the body is not valid JSON");
  return j;
}

void require_fields(const Json& body, std::span<const std::string_view> known, std::span<const std::string_view> extra) {
  require_object(body);
  for (auto it = body.begin(); it != body.end(); ++it) {
    if (listed(known, it.key()) || listed(extra, it.key())) continue;
    std::string names;
    for (auto k : known) names += (names.empty() ? "" : ", ") + std::string(k);
    fail(it.key(), "unknown field (known: " + names + ")");
  }
}

bus::FaultSpec parse_fault_spec(const Json& body, std::uint32_t bus_baud, std::span<const std::string_view> extra_fields) {
  require_object(body);
  auto kit = body.find("kind");
  if (kit == body.end()) fail("kind", "is required (one of " + kind_names() + ")");
  if (!kit->is_string()) fail("kind", "must be a string");
  const bus::FaultKindInfo* info = bus::find_fault_kind(kit->get_ref<const std::string&>());
  if (info == nullptr) fail("kind", "unknown fault kind " + in_quotes(kit->get_ref<const std::string&>()));
  std::vector<std::string_view> known = {"kind", bus::servo_param().name, bus::probability_param().name,
                                         bus::duration_param().name};
  for (const auto& p : info->params) known.push_back(p.name);
  for (auto it = body.begin(); it != body.end(); ++it)  // another kind's parameter: say so, not "unknown"
    if (!listed(known, it.key()) && !listed(extra_fields, it.key()) && bus::is_fault_param_name(it.key()))
      fail(it.key(), "does not apply to kind " + in_quotes(info->name));
  require_fields(body, known, extra_fields);

  bus::FaultSpec spec;
  spec.kind = info->kind;
  for (auto it = body.begin(); it != body.end(); ++it) {
    const std::string& key = it.key();
    const Json& v = it.value();
    if (key == "kind") continue;
    if (key == bus::servo_param().name) {
      if (!v.is_null()) spec.servo = static_cast<std::uint8_t>(param_field(v, bus::servo_param(), bus_baud));
    } else if (key == bus::probability_param().name) {
      spec.probability = param_field(v, bus::probability_param(), bus_baud);
    } else if (key == bus::duration_param().name) {
      if (!v.is_null()) spec.duration_us = static_cast<TimeUs>(param_field(v, bus::duration_param(), bus_baud)) * 1000;
    } else if (listed(extra_fields, key)) {
      continue;
    } else if (const bus::FaultParam* param = bus::find_fault_param(*info, key)) {
      param->set(spec, param_field(v, *param, bus_baud));
    }
  }
  for (const auto& p : info->params) {
    if (body.contains(p.name)) continue;
    if (p.required) fail(p.name, "is required for kind " + in_quotes(info->name));
    if (p.default_value) p.set(spec, *p.default_value);
  }
  try {
    bus::validate_fault_spec(spec, bus_baud);  // the rules across fields (servo, probability, as)
  } catch (const bus::FieldError& e) {
    fail(e.field(), e.reason());
  }
  return spec;
}

PowerAction parse_power_action(const Json& body, std::string_view field, std::span<const std::string_view> extra_fields) {
  require_fields(body, std::array{field}, extra_fields);
  auto it = body.find(std::string(field));
  if (it == body.end()) fail(field, "is required (\"off\", \"on\" or \"cycle\")");
  if (!it->is_string()) fail(field, "must be \"off\", \"on\" or \"cycle\"");
  const auto& s = it->get_ref<const std::string&>();
  if (s == "off") return PowerAction::Off;
  if (s == "on") return PowerAction::On;
  if (s == "cycle") return PowerAction::Cycle;
  fail(field, "must be \"off\", \"on\" or \"cycle\", not " + in_quotes(s));
}

std::int32_t parse_servo_mode(const Json& body) {
  require_fields(body, std::array<std::string_view, 1>{"mode"});
  auto it = body.find("mode");
  if (it == body.end()) fail("mode", "is required (\"serial\", \"rc_position\" or \"rc_wheel\")");
  if (!it->is_string()) fail("mode", "must be \"serial\", \"rc_position\" or \"rc_wheel\"");
  const auto& s = it->get_ref<const std::string&>();
  for (std::int32_t m = 0; m <= 2; ++m)
    if (s == servo_mode_name(m)) return m;
  fail("mode", "must be \"serial\", \"rc_position\" or \"rc_wheel\", not " + in_quotes(s));
}

std::string_view servo_mode_name(std::int32_t rc_mode) {
  switch (rc_mode) {
    case 1: return "rc_position";
    case 2: return "rc_wheel";
    default: return "serial";
  }
}

EnvironmentChange parse_environment(const Json& body, std::span<const std::string_view> extra_fields) {
  require_fields(body, std::array<std::string_view, 2>{bus::kSupplyMvRange.name, bus::kAmbientDcRange.name}, extra_fields);
  EnvironmentChange change;
  for (auto it = body.begin(); it != body.end(); ++it) {
    const std::string& key = it.key();
    if (key == bus::kSupplyMvRange.name) change.supply_mv = env_field(it.value(), bus::kSupplyMvRange);
    else if (key == bus::kAmbientDcRange.name) change.ambient_dc = env_field(it.value(), bus::kAmbientDcRange);
  }
  if (!change.supply_mv && !change.ambient_dc) throw RequestError("supply_mv", "give supply_mv and/or ambient_dc");
  return change;
}

std::string parse_console_line(const Json& body) {
  require_object(body);
  const Json* line = nullptr;
  for (auto it = body.begin(); it != body.end(); ++it) {
    if (it.key() == "line") line = &it.value();
    else fail(it.key(), "unknown field (expected line)");
  }
  if (line == nullptr) fail("line", "is required (the LSS text to put on the bus, e.g. \"#1QD\")");
  if (!line->is_string()) fail("line", "must be a string");
  std::string text = line->get<std::string>();
  if (text.empty()) fail("line", "is empty");
  if (text.size() > kMaxConsoleLineBytes)
    fail("line", "is " + std::to_string(text.size()) + " bytes; at most " + std::to_string(kMaxConsoleLineBytes));
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\r' || c == '\n') continue;
    if (c < 0x20 || c > 0x7e)
      fail("line", "byte " + std::to_string(i) + " is " + (c > 0x7e ? "not ASCII" : "a control character") +
                       " (printable ASCII, \\r and \\n only)");
  }
  if (text.back() != '\r' && text.back() != '\n') text += '\r';
  return text;
}

std::string_view power_state_name(servo::PowerState state) {
  switch (state) {
    case servo::PowerState::Off: return "off";
    case servo::PowerState::Booting: return "booting";
    case servo::PowerState::Serial: return "serial";
    case servo::PowerState::Rc: return "rc";
    case servo::PowerState::FirmwareUpdate: return "firmware_update";
  }
  return "unknown";
}

std::string field_message(std::string_view field, std::string_view reason) {
  return "field " + in_quotes(field) + ": " + std::string(reason);
}

std::string_view power_action_name(PowerAction action) {
  switch (action) {
    case PowerAction::Off: return "off";
    case PowerAction::On: return "on";
    case PowerAction::Cycle: return "cycle";
  }
  return "?";
}

Json to_json(const ServoView& s, bool brief) {
  Json j = {
      {"slot", s.slot},
      {"id", s.id},
      {"model", s.model},
      {"serial", s.serial},
      {"powered", s.powered},
      {"power_state", power_state_name(s.power_state)},
      {"mode", servo_mode_name(s.rc_mode)},
      {"status", s.status},
      {"safe_mode_reason", s.safe_mode_reason},
      {"position_ddeg", s.position_ddeg},
      {"target_ddeg", s.target_ddeg ? Json(*s.target_ddeg) : Json(nullptr)},
      {"velocity_ddeg_s", s.velocity_ddeg_s},
      {"current_ma", s.current_ma},
      {"voltage_mv", s.voltage_mv},
      {"temperature_dc", s.temperature_dc},
      {"winding_dc", s.winding_dc},
      {"case_dc", s.case_dc},
      {"led", s.led},
      {"blink", s.blink},
  };
  if (!brief) {
    j["session"] = s.session;  // the maps convert in one pass, key order kept
    j["eeprom"] = s.eeprom;
  }
  return j;
}

Json bus_json(ControlTarget& bus) {
  Json j = {{"name", bus.name()}, {"baud", bus.baud()}, {"servo_count", bus.servo_count()},
            {"counters", to_json(bus.counters())}, {"environment", to_json(bus.environment())},
            {"fault_count", bus.faults().size()}};
  if (auto rt = bus.real_time()) {
    j["real_time"] = {{"wakeups", rt->wakeups},
                      {"resyncs", rt->resyncs},
                      {"lost_us", rt->lost_us},
                      {"max_lag_us", rt->max_lag_us},
                      {"late_ticks", rt->late_ticks},
                      {"reply_bytes", rt->reply_bytes},
                      {"reply_byte_late_us",
                       {{"p50", rt->reply_byte_late_p50_us},
                        {"p90", rt->reply_byte_late_p90_us},
                        {"p99", rt->reply_byte_late_p99_us},
                        {"max", rt->reply_byte_late_max_us}}}};
  }
  return j;
}

Json to_json(const bus::ActiveFault& f, TimeUs now_us) {
  const bus::FaultKindInfo& info = bus::fault_kind_info(f.spec.kind);
  Json j = {
      {"id", f.id},
      {"kind", info.name},
      {"servo", nullptr},
      {"probability", f.spec.probability},
      {"duration_ms", nullptr},
      {"added_us", f.added_us},
      {"expires_us", nullptr},
      {"remaining_ms", nullptr},
  };
  if (f.spec.servo) j["servo"] = *f.spec.servo;
  if (f.spec.duration_us) j["duration_ms"] = *f.spec.duration_us / 1000;
  if (f.expires_us) {
    j["expires_us"] = *f.expires_us;
    j["remaining_ms"] = *f.expires_us > now_us ? (*f.expires_us - now_us) / 1000 : 0;
  }
  for (const auto& p : info.params) {
    const double v = p.get(f.spec);
    j[std::string(p.name)] = p.integer ? Json(static_cast<std::int64_t>(v)) : Json(v);
  }
  return j;
}

Json to_json(const bus::BusCounters& c) {
  Json j = Json::object();
  for (const auto& row : bus::kBusCounters) j[std::string(row.name)] = c.*row.field;
  return j;
}

Json to_json(const Environment& env) { return {{"supply_mv", env.supply_mv}, {"ambient_dc", env.ambient_dc}}; }

std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

std::string escape_for_log(std::string_view text, std::size_t max_len) { return protocol::printable(text, max_len); }

}  // namespace lss::control
