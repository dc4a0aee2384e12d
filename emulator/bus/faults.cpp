// The fault-kind table and the validation that reads it (the bus applies the
// faults: fault_effects.cpp). Limits are sanity bounds of a request, not
// physical facts: the physics decides what a fault does; these keep every kind
// meaningful and every computation far from overflow.
#include "emulator/bus/faults.hpp"

#include <array>
#include <cmath>
#include <string>

namespace lss::bus {

namespace {

// ---- Parameters of the kinds -------------------------------------------------
// delay_ms: hosts wait at most a few hundred ms; 60 s is plenty. torque_mnm:
// 100 N·m is far beyond any LSS. offset_ddeg: ±3600.0°. watts: 100 W takes any
// LSS past 85 °C in seconds.

constexpr FaultParam kBitFlips{"bit_flips", true, "bits", 1, 64, false, false, 1.0,
                               "bits flipped in each affected reply",
                               [](const FaultSpec& s) { return double(s.bit_flips); },
                               [](FaultSpec& s, double v) { s.bit_flips = std::int32_t(std::llround(v)); }};
constexpr FaultParam kDelayMs{"delay_ms", true, "ms", 1, 60'000, false, true, std::nullopt,
                              "extra delay of each affected reply",
                              [](const FaultSpec& s) { return double(s.delay_ms); },
                              [](FaultSpec& s, double v) { s.delay_ms = std::int32_t(std::llround(v)); }};
constexpr FaultParam kBytesPerS{"bytes_per_s", true, "B/s", 1, 0, true, true, std::nullopt,
                                "random bytes per second put on the line (at most what the line carries)",
                                [](const FaultSpec& s) { return double(s.bytes_per_s); },
                                [](FaultSpec& s, double v) { s.bytes_per_s = std::int32_t(std::llround(v)); }};
constexpr FaultParam kTorqueMnm{"torque_mnm", true, "mN·m", -100'000, 100'000, false, true, std::nullopt,
                                "external torque on the joint (signed)",
                                [](const FaultSpec& s) { return double(s.torque_mnm); },
                                [](FaultSpec& s, double v) { s.torque_mnm = std::int32_t(std::llround(v)); }};
constexpr FaultParam kWatts{"watts", false, "W", 0, 100, false, true, std::nullopt, "extra heat into the case node",
                            [](const FaultSpec& s) { return s.watts; }, [](FaultSpec& s, double v) { s.watts = v; }};
constexpr FaultParam kOffsetDdeg{"offset_ddeg", true, "0.1°", -36'000, 36'000, false, true, std::nullopt,
                                 "encoder error (signed)",
                                 [](const FaultSpec& s) { return double(s.offset_ddeg); },
                                 [](FaultSpec& s, double v) { s.offset_ddeg = std::int32_t(std::llround(v)); }};
constexpr FaultParam kAs{"as", true, "ID", 0, kMaxServoId, false, true, std::nullopt,
                         "the other ID the servo also answers to",
                         [](const FaultSpec& s) { return double(s.as_id); },
                         [](FaultSpec& s, double v) { s.as_id = std::uint8_t(std::llround(v)); }};

constexpr std::array kCorruptParams{kBitFlips};
constexpr std::array kDelayParams{kDelayMs};
constexpr std::array kNoiseParams{kBytesPerS};
constexpr std::array kTorqueParams{kTorqueMnm};
constexpr std::array kHeatParams{kWatts};
constexpr std::array kOffsetParams{kOffsetDdeg};
constexpr std::array kAsParams{kAs};

// ---- Parameters every kind has ---------------------------------------------------
constexpr double kWeekMs = 7.0 * 24 * 3600 * 1000;
constexpr std::array<FaultParam, 3> kCommon{{
    {"servo", true, "ID", 0, kMaxServoId, false, false, std::nullopt, "target servo (omit: the whole bus)", nullptr,
     nullptr},
    {"probability", false, "", 0, 1, false, false, 1.0, "chance per reply or frame (per-event kinds)", nullptr, nullptr},
    {"duration_ms", true, "ms", 1, kWeekMs, false, false, std::nullopt, "lifetime (omit: until removed)", nullptr,
     nullptr},
}};

// ---- The kinds ------------------------------------------------------------------
using On = FaultActsOn;
using Srv = FaultServo;
constexpr std::array<FaultKindInfo, 11> kKinds{{
    {FaultKind::DropReply, "drop_reply", On::Reply, true, Srv::Optional, {}, "a reply is not sent: the host times out"},
    {FaultKind::CorruptReply, "corrupt_reply", On::Reply, true, Srv::Optional, kCorruptParams,
     "random bits of a reply are flipped: a malformed reply"},
    {FaultKind::DelayReply, "delay_reply", On::Reply, true, Srv::Optional, kDelayParams, "a reply leaves late"},
    {FaultKind::TruncateReply, "truncate_reply", On::Reply, true, Srv::Optional, {},
     "a reply is cut short: its final `\\r` never comes"},
    {FaultKind::Noise, "noise", On::Wire, true, Srv::Forbidden, kNoiseParams, "random bytes on the line nobody asked for"},
    {FaultKind::Silent, "silent", On::Addressing, true, Srv::Optional, {},
     "the servo hears nothing (no replies, actions ignored)"},
    {FaultKind::Block, "block", On::Physics, false, Srv::Optional, {},
     "the joint is locked: the servo stalls (`Q` 8 stuck / 9 blocked), current rises, it heats and may trip safe "
     "mode 1 or 3 on its own"},
    {FaultKind::ExternalTorque, "external_torque", On::Physics, false, Srv::Optional, kTorqueParams,
     "a torque pushes the joint (a limp horn turns; a holding servo draws current)"},
    {FaultKind::Heat, "heat", On::Thermal, false, Srv::Optional, kHeatParams,
     "extra heat into the case: `QT` rises; at 85 °C safe mode 3"},
    {FaultKind::EncoderOffset, "encoder_offset", On::Physics, false, Srv::Optional, kOffsetParams,
     "the encoder reads off: `QD` shifts, the servo holds the wrong place"},
    {FaultKind::DuplicateId, "duplicate_id", On::Addressing, true, Srv::Required, kAsParams,
     "the servo also answers to ID `as`: replies collide"},
}};

constexpr std::array<FaultKind, kKinds.size()> kKindOrder = [] {
  std::array<FaultKind, kKinds.size()> out{};
  for (std::size_t i = 0; i < kKinds.size(); ++i) out[i] = kKinds[i].kind;
  return out;
}();

std::string quoted(std::string_view name) { return "'" + std::string(name) + "'"; }

std::string number_text(double x, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(x));
  std::string s = std::to_string(x);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

std::string between_text(double min, double max, bool integer) {
  return "must be between " + number_text(min, integer) + " and " + number_text(max, integer);
}

void check_range(std::string_view field, double value, double min, double max, bool integer) {
  if (!std::isfinite(value) || value < min || value > max) throw FieldError(std::string(field), between_text(min, max, integer));
}

void check_range(const IntRange& range, double value) { check_range(range.name, value, range.min, range.max, true); }

std::string_view acts_on_name(FaultActsOn on) {
  switch (on) {
    case FaultActsOn::Reply: return "reply";
    case FaultActsOn::Wire: return "wire";
    case FaultActsOn::Addressing: return "addressing";
    case FaultActsOn::Physics: return "physics";
    case FaultActsOn::Thermal: return "thermal";
  }
  return "?";
}

std::span<const FaultKindInfo> fault_kinds() { return kKinds; }

const FaultKindInfo* find_fault_kind(std::string_view name) {
  for (const auto& k : kKinds)
    if (k.name == name) return &k;
  return nullptr;
}

const FaultKindInfo& fault_kind_info(FaultKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k;
  throw FieldError("kind", "unknown fault kind");
}

std::string_view fault_kind_name(FaultKind kind) {
  const auto i = static_cast<std::size_t>(kind);
  return i < kKinds.size() ? kKinds[i].name : "unknown";
}

std::optional<FaultKind> fault_kind_from_name(std::string_view name) {
  const FaultKindInfo* k = find_fault_kind(name);
  if (k == nullptr) return std::nullopt;
  return k->kind;
}

std::span<const FaultKind> all_fault_kinds() { return kKindOrder; }

std::span<const FaultParam> common_fault_params() { return kCommon; }
const FaultParam& servo_param() { return kCommon[0]; }
const FaultParam& probability_param() { return kCommon[1]; }
const FaultParam& duration_param() { return kCommon[2]; }

const FaultParam* find_fault_param(const FaultKindInfo& kind, std::string_view name) {
  for (const auto& p : kind.params)
    if (p.name == name) return &p;
  return nullptr;
}

bool is_fault_param_name(std::string_view name) {
  for (const auto& k : kKinds)
    if (find_fault_param(k, name) != nullptr) return true;
  return false;
}

FaultLimits fault_param_limits(const FaultParam& param, std::uint32_t bus_baud) {
  return {param.min, param.max_is_line_capacity ? static_cast<double>(bus_baud / 10) : param.max};
}

std::string fault_param_range_text(const FaultParam& param) {
  return number_text(param.min, param.integer) + ".." +
         (param.max_is_line_capacity ? std::string("baud/10") : number_text(param.max, param.integer));
}

void check_fault_param(const FaultParam& param, double value, std::uint32_t bus_baud) {
  const FaultLimits lim = fault_param_limits(param, bus_baud);
  if (!param.max_is_line_capacity) return check_range(param.name, value, lim.min, lim.max, param.integer);
  if (!std::isfinite(value) || value < lim.min || value > lim.max)
    throw FieldError(std::string(param.name), between_text(lim.min, lim.max, param.integer) +
                                                  " (baud/10: the bytes per second the line carries)");
}

void validate_fault_spec(const FaultSpec& spec, std::uint32_t bus_baud) {
  if (static_cast<std::size_t>(spec.kind) >= kKinds.size()) throw FieldError("kind", "unknown fault kind");
  const FaultKindInfo& info = fault_kind_info(spec.kind);
  const std::string kind = quoted(info.name);
  if (spec.servo) check_fault_param(servo_param(), *spec.servo, bus_baud);
  check_fault_param(probability_param(), spec.probability, bus_baud);
  if (spec.duration_us) check_fault_param(duration_param(), static_cast<double>(*spec.duration_us) / 1000.0, bus_baud);
  if (info.servo == FaultServo::Required && !spec.servo) throw FieldError("servo", "is required for kind " + kind);
  if (info.servo == FaultServo::Forbidden && spec.servo)
    throw FieldError("servo", "kind " + kind + " is on the shared line of the whole bus: omit servo");
  if (!info.per_event && spec.probability != 1.0)
    throw FieldError("probability", "kind " + kind + " is a steady condition: probability must be 1");
  for (const auto& p : info.params) check_fault_param(p, p.get(spec), bus_baud);
  if (spec.kind == FaultKind::DuplicateId && spec.as_id == *spec.servo)
    throw FieldError("as", "must differ from the servo's own ID");
}

std::string fault_kinds_markdown() {
  auto param_text = [](const FaultParam& p) {
    std::string s = "`" + std::string(p.name) + "` (";
    if (!p.unit.empty()) s += std::string(p.unit) + ", ";
    s += fault_param_range_text(p);
    if (p.required) s += ", required";
    else if (p.default_value) s += ", default " + number_text(*p.default_value, p.integer);
    return s + ")";
  };
  std::string out = "| field | meaning |\n| --- | --- |\n";
  for (const auto& p : kCommon) out += "| " + param_text(p) + " | " + std::string(p.doc) + " |\n";
  out += "\n| kind | acts on | parameters | what the host sees |\n| --- | --- | --- | --- |\n";
  for (const auto& k : kKinds) {
    std::string ps;
    for (const auto& p : k.params) ps += (ps.empty() ? "" : ", ") + param_text(p);
    if (k.servo == FaultServo::Required) ps += (ps.empty() ? "" : ", ") + std::string("`servo` required");
    if (k.servo == FaultServo::Forbidden) ps += (ps.empty() ? "" : ", ") + std::string("no `servo` (whole bus)");
    if (!k.per_event) ps += (ps.empty() ? "" : ", ") + std::string("`probability` 1 (steady)");
    out += "| `" + std::string(k.name) + "` | " + std::string(acts_on_name(k.acts_on)) + " | " + (ps.empty() ? "—" : ps) +
           " | " + std::string(k.doc) + " |\n";
  }
  return out;
}

}  // namespace lss::bus
