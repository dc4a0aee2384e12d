// JSON mapping and validation of the control API (see json.hpp). The limits
// below are API limits (what a request may ask for), not physical facts: the
// physics decides what a fault does; these only keep requests sane.
#include "emulator/control/json.hpp"

#include <array>
#include <cmath>
#include <string>

namespace lss::control {
namespace {

using bus::FaultKind;

// ---- The fault kinds of the API: names, parameters, bounds ----------------
// bytes_per_s: 921600 baud moves 92160 B/s, so 100000 covers every baud.
// delay_ms: clients wait at most a few hundred ms; 60 s is plenty.
constexpr std::array kCorruptParams{FaultParamInfo{"bit_flips", true, 1, 64, 1.0, "bits flipped in each affected reply"}};
constexpr std::array kDelayParams{FaultParamInfo{"delay_ms", true, 1, 60000, std::nullopt, "extra delay of each affected reply, ms"}};
constexpr std::array kNoiseParams{FaultParamInfo{"bytes_per_s", true, 1, 100000, std::nullopt, "random bytes per second put on the line"}};
constexpr std::array kTorqueParams{FaultParamInfo{"torque_mnm", true, -100000, 100000, std::nullopt, "external torque on the joint, mN·m (signed)"}};
constexpr std::array kHeatParams{FaultParamInfo{"watts", false, 0, 100, std::nullopt, "extra heat into the case node, W"}};
constexpr std::array kOffsetParams{FaultParamInfo{"offset_ddeg", true, -36000, 36000, std::nullopt, "encoder error, tenths of a degree (signed)"}};
constexpr std::array kAsParams{FaultParamInfo{"as", true, 0, 253, std::nullopt, "the other ID the servo also answers to"}};

constexpr std::array<FaultKindInfo, 11> kKinds{{
    {FaultKind::DropReply, "drop_reply", false, true, {}, "a reply is not sent (the host times out)"},
    {FaultKind::CorruptReply, "corrupt_reply", false, true, kCorruptParams, "random bits of a reply are flipped"},
    {FaultKind::DelayReply, "delay_reply", false, true, kDelayParams, "a reply leaves late"},
    {FaultKind::TruncateReply, "truncate_reply", false, true, {}, "a reply is cut short (no final \\r)"},
    {FaultKind::Noise, "noise", false, true, kNoiseParams, "random bytes on the line"},
    {FaultKind::Silent, "silent", false, true, {}, "the servo hears nothing"},
    {FaultKind::Block, "block", false, false, {}, "the joint is locked: stall current, heat, status 8/9"},
    {FaultKind::ExternalTorque, "external_torque", false, false, kTorqueParams, "a torque pushes the joint"},
    {FaultKind::Heat, "heat", false, false, kHeatParams, "extra heat into the case (QT rises, safe mode 3)"},
    {FaultKind::EncoderOffset, "encoder_offset", false, false, kOffsetParams, "the encoder reads off by an offset"},
    {FaultKind::DuplicateId, "duplicate_id", true, true, kAsParams, "the servo also answers to another ID (replies collide)"},
}};

constexpr std::size_t kMaxDepth = 16;

// Common fault fields and bounds.
constexpr double kMaxDurationMs = 7.0 * 24 * 3600 * 1000;  // a week
constexpr std::int32_t kMaxServoId = 253;                   // 254 is broadcast
// Environment bounds: a dead supply up to twice the LSS's 12 V maximum;
// ambient from −40 °C to 125 °C (tenths of °C).
constexpr std::int32_t kMinSupplyMv = 0, kMaxSupplyMv = 24000;
constexpr std::int32_t kMinAmbientDc = -400, kMaxAmbientDc = 1250;

std::string in_quotes(std::string_view field) { return "'" + escape_for_log(field) + "'"; }

[[noreturn]] void fail(std::string_view field, const std::string& what) {
  throw RequestError(std::string(field), "field " + in_quotes(field) + ": " + what);
}

const Json& require_object(const Json& body) {
  if (!body.is_object()) throw RequestError("", "the body must be a JSON object");
  return body;
}

double number_field(const Json& v, std::string_view field, bool integer, double min, double max) {
  if (!v.is_number()) fail(field, integer ? "must be an integer" : "must be a number");
  double d = v.get<double>();
  if (!std::isfinite(d)) fail(field, "must be finite");
  if (integer && (v.is_number_float() && std::floor(d) != d)) fail(field, "must be an integer");
  if (d < min || d > max) {
    auto fmt = [&](double x) {
      if (integer) return std::to_string(static_cast<long long>(x));
      std::string s = std::to_string(x);
      while (!s.empty() && s.back() == '0') s.pop_back();
      if (!s.empty() && s.back() == '.') s.pop_back();
      return s;
    };
    fail(field, "must be between " + fmt(min) + " and " + fmt(max));
  }
  return d;
}

std::int32_t int_field(const Json& v, std::string_view field, std::int32_t min, std::int32_t max) {
  return static_cast<std::int32_t>(number_field(v, field, true, min, max));
}

void set_param(bus::FaultSpec& spec, std::string_view name, double value) {
  auto i = static_cast<std::int32_t>(std::llround(value));
  if (name == "bit_flips") spec.bit_flips = i;
  else if (name == "delay_ms") spec.delay_ms = i;
  else if (name == "bytes_per_s") spec.bytes_per_s = i;
  else if (name == "torque_mnm") spec.torque_mnm = i;
  else if (name == "watts") spec.watts = value;
  else if (name == "offset_ddeg") spec.offset_ddeg = i;
  else if (name == "as") spec.as_id = static_cast<std::uint8_t>(i);
}

Json get_param(const bus::FaultSpec& spec, std::string_view name) {
  if (name == "bit_flips") return spec.bit_flips;
  if (name == "delay_ms") return spec.delay_ms;
  if (name == "bytes_per_s") return spec.bytes_per_s;
  if (name == "torque_mnm") return spec.torque_mnm;
  if (name == "watts") return spec.watts;
  if (name == "offset_ddeg") return spec.offset_ddeg;
  if (name == "as") return spec.as_id;
  return nullptr;
}

bool is_param_of_any_kind(std::string_view name) {
  for (const auto& k : kKinds)
    for (const auto& p : k.params)
      if (p.name == name) return true;
  return false;
}

bool listed(std::span<const std::string_view> names, std::string_view name) {
  for (auto n : names)
    if (n == name) return true;
  return false;
}

}  // namespace

std::span<const FaultKindInfo> fault_kinds() { return kKinds; }

const FaultKindInfo* find_fault_kind(std::string_view name) {
  for (const auto& k : kKinds)
    if (k.name == name) return &k;
  return nullptr;
}

const FaultKindInfo& fault_kind_info(bus::FaultKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k;
  return kKinds[0];  // unreachable: every FaultKind has a row (checked by a unit test)
}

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

bus::FaultSpec parse_fault_spec(const Json& body, std::span<const std::string_view> extra_fields) {
  require_object(body);
  auto kit = body.find("kind");
  if (kit == body.end()) fail("kind", "is required (one of drop_reply, corrupt_reply, delay_reply, truncate_reply, noise, silent, block, external_torque, heat, encoder_offset, duplicate_id)");
  if (!kit->is_string()) fail("kind", "must be a string");
  const FaultKindInfo* info = find_fault_kind(kit->get_ref<const std::string&>());
  if (info == nullptr) fail("kind", "unknown fault kind " + in_quotes(kit->get_ref<const std::string&>()));

  bus::FaultSpec spec;
  spec.kind = info->kind;
  for (auto it = body.begin(); it != body.end(); ++it) {
    const std::string& key = it.key();
    const Json& v = it.value();
    if (key == "kind") continue;
    if (key == "servo") {
      if (!v.is_null()) spec.servo = static_cast<std::uint8_t>(int_field(v, key, 0, kMaxServoId));
    } else if (key == "probability") {
      spec.probability = number_field(v, key, false, 0.0, 1.0);
    } else if (key == "duration_ms") {
      if (!v.is_null()) spec.duration_us = static_cast<TimeUs>(number_field(v, key, true, 1, kMaxDurationMs)) * 1000;
    } else if (listed(extra_fields, key)) {
      continue;
    } else {
      const FaultParamInfo* param = nullptr;
      for (const auto& p : info->params)
        if (p.name == key) param = &p;
      if (param == nullptr) {
        if (is_param_of_any_kind(key)) fail(key, "does not apply to kind " + in_quotes(info->name));
        fail(key, "unknown field");
      }
      set_param(spec, key, number_field(v, key, param->integer, param->min, param->max));
    }
  }
  for (const auto& p : info->params) {
    if (body.contains(p.name)) continue;
    if (!p.default_value) fail(p.name, "is required for kind " + in_quotes(info->name));
    set_param(spec, p.name, *p.default_value);
  }
  if (info->needs_servo && !spec.servo) fail("servo", "is required for kind " + in_quotes(info->name));
  if (!info->per_event && spec.probability != 1.0)
    fail("probability", "kind " + in_quotes(info->name) + " is a steady condition: probability must be 1");
  if (info->kind == FaultKind::DuplicateId && spec.servo && *spec.servo == spec.as_id)
    fail("as", "must differ from the servo's own ID");
  return spec;
}

PowerAction parse_power_action(const Json& body, std::string_view field) {
  require_object(body);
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
  require_object(body);
  for (auto it = body.begin(); it != body.end(); ++it)
    if (it.key() != "mode") fail(it.key(), "unknown field");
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
  require_object(body);
  EnvironmentChange change;
  for (auto it = body.begin(); it != body.end(); ++it) {
    const std::string& key = it.key();
    if (key == "supply_mv") change.supply_mv = int_field(it.value(), key, kMinSupplyMv, kMaxSupplyMv);
    else if (key == "ambient_dc") change.ambient_dc = int_field(it.value(), key, kMinAmbientDc, kMaxAmbientDc);
    else if (!listed(extra_fields, key)) fail(key, "unknown field (expected supply_mv and/or ambient_dc)");
  }
  if (!change.supply_mv && !change.ambient_dc) throw RequestError("supply_mv", "give supply_mv and/or ambient_dc");
  return change;
}

std::string_view power_action_name(PowerAction action) {
  switch (action) {
    case PowerAction::Off: return "off";
    case PowerAction::On: return "on";
    case PowerAction::Cycle: return "cycle";
  }
  return "?";
}

Json to_json(const ServoView& s) {
  Json j = {
      {"slot", s.slot},
      {"id", s.id},
      {"model", s.model},
      {"serial", s.serial},
      {"powered", s.powered},
      {"power_state", s.power_state},
      {"mode", s.mode},
      {"status", s.status},
      {"safe_mode_reason", s.safe_mode_reason},
      {"position_ddeg", s.position_ddeg},
      {"target_ddeg", nullptr},
      {"velocity_ddeg_s", s.velocity_ddeg_s},
      {"current_ma", s.current_ma},
      {"voltage_mv", s.voltage_mv},
      {"temperature_dc", s.temperature_dc},
      {"led", s.led},
      {"session", Json::object()},
      {"eeprom", Json::object()},
  };
  if (s.target_ddeg) j["target_ddeg"] = *s.target_ddeg;
  for (const auto& [k, v] : s.session) j["session"][k] = v;
  for (const auto& [k, v] : s.eeprom) j["eeprom"][k] = v;
  return j;
}

Json to_json(const bus::ActiveFault& f, TimeUs now_us) {
  const FaultKindInfo& info = fault_kind_info(f.spec.kind);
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
  for (const auto& p : info.params) j[std::string(p.name)] = get_param(f.spec, p.name);
  return j;
}

Json to_json(const bus::BusCounters& c) {
  return {
      {"bytes_in", c.bytes_in},
      {"bytes_out", c.bytes_out},
      {"frames_in", c.frames_in},
      {"replies_out", c.replies_out},
      {"replies_dropped", c.replies_dropped},
      {"replies_corrupted", c.replies_corrupted},
      {"collisions", c.collisions},
      {"garbage_bytes", c.garbage_bytes},
      {"replies_delayed", c.replies_delayed},
      {"replies_truncated", c.replies_truncated},
      {"noise_bytes", c.noise_bytes},
      {"host_bytes_overflowed", c.host_bytes_overflowed},
      {"frames_unheard", c.frames_unheard},
  };
}

Json to_json(const Environment& env) { return {{"supply_mv", env.supply_mv}, {"ambient_dc", env.ambient_dc}}; }

std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

std::string escape_for_log(std::string_view text, std::size_t max_len) {
  std::string out;
  for (char c : text) {
    if (out.size() >= max_len) {
      out += "...";
      break;
    }
    auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f && c != '\\') {
      out += c;
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

}  // namespace lss::control
