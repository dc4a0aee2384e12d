// Fault kinds' names and parameter validation (the bus applies them: fault_effects.cpp).
#include "emulator/bus/faults.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lss::bus {

namespace {

struct KindName {
  FaultKind kind;
  std::string_view name;
};

constexpr std::array<KindName, 11> kKindNames{{
    {FaultKind::DropReply, "drop_reply"},
    {FaultKind::CorruptReply, "corrupt_reply"},
    {FaultKind::DelayReply, "delay_reply"},
    {FaultKind::TruncateReply, "truncate_reply"},
    {FaultKind::Noise, "noise"},
    {FaultKind::Silent, "silent"},
    {FaultKind::Block, "block"},
    {FaultKind::ExternalTorque, "external_torque"},
    {FaultKind::Heat, "heat"},
    {FaultKind::EncoderOffset, "encoder_offset"},
    {FaultKind::DuplicateId, "duplicate_id"},
}};

constexpr std::array<FaultKind, 11> kKinds{
    FaultKind::DropReply, FaultKind::CorruptReply, FaultKind::DelayReply, FaultKind::TruncateReply,
    FaultKind::Noise,     FaultKind::Silent,       FaultKind::Block,      FaultKind::ExternalTorque,
    FaultKind::Heat,      FaultKind::EncoderOffset, FaultKind::DuplicateId,
};

// Parameter ranges: generous bounds that keep every kind meaningful and
// every computation far from overflow.
constexpr std::int32_t kMaxBitFlips = 64;
constexpr std::int32_t kMaxDelayMs = 60'000;
constexpr std::int32_t kMaxTorqueMnm = 100'000;   // 100 N·m: far beyond any LSS
constexpr double kMaxHeatW = 1000.0;
constexpr std::int32_t kMaxOffsetDdeg = 36'000;   // ±3600.0°
constexpr std::uint8_t kMaxId = 250;

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

}  // namespace

std::string_view fault_kind_name(FaultKind kind) {
  for (const auto& kn : kKindNames)
    if (kn.kind == kind) return kn.name;
  return "unknown";
}

std::optional<FaultKind> fault_kind_from_name(std::string_view name) {
  for (const auto& kn : kKindNames)
    if (kn.name == name) return kn.kind;
  return std::nullopt;
}

std::span<const FaultKind> all_fault_kinds() { return kKinds; }

void validate_fault_spec(const FaultSpec& spec, std::uint32_t bus_baud) {
  if (fault_kind_name(spec.kind) == "unknown") bad("kind", "unknown fault kind");
  if (!(spec.probability >= 0.0 && spec.probability <= 1.0)) bad("probability", "must be within [0, 1]");
  if (spec.duration_us && *spec.duration_us <= 0) bad("duration_ms", "must be positive (omit it: until removed)");
  if (spec.servo && *spec.servo > kMaxId) bad("servo", "an ID is 0..250");
  const bool per_event = spec.kind == FaultKind::DropReply || spec.kind == FaultKind::CorruptReply ||
                         spec.kind == FaultKind::DelayReply || spec.kind == FaultKind::TruncateReply ||
                         spec.kind == FaultKind::Noise || spec.kind == FaultKind::Silent ||
                         spec.kind == FaultKind::DuplicateId;
  if (!per_event && spec.probability != 1.0)
    bad("probability", std::string(fault_kind_name(spec.kind)) + " is a steady condition: probability must be 1");
  switch (spec.kind) {
    case FaultKind::CorruptReply:
      if (spec.bit_flips < 1 || spec.bit_flips > kMaxBitFlips) bad("bit_flips", "must be 1..64");
      break;
    case FaultKind::DelayReply:
      if (spec.delay_ms < 1 || spec.delay_ms > kMaxDelayMs) bad("delay_ms", "must be 1..60000");
      break;
    case FaultKind::Noise: {
      const std::int64_t line_capacity = bus_baud / 10;  // bytes per second the line can carry
      if (spec.bytes_per_s < 1 || spec.bytes_per_s > line_capacity)
        bad("bytes_per_s", "must be 1.." + std::to_string(line_capacity) + " (the line's capacity at the bus baud)");
      if (spec.servo) bad("servo", "noise is on the shared line of the whole bus: omit servo");
      break;
    }
    case FaultKind::ExternalTorque:
      if (spec.torque_mnm < -kMaxTorqueMnm || spec.torque_mnm > kMaxTorqueMnm)
        bad("torque_mnm", "must be within ±100000");
      break;
    case FaultKind::Heat:
      if (!std::isfinite(spec.watts) || spec.watts < 0.0 || spec.watts > kMaxHeatW) bad("watts", "must be 0..1000");
      break;
    case FaultKind::EncoderOffset:
      if (spec.offset_ddeg < -kMaxOffsetDdeg || spec.offset_ddeg > kMaxOffsetDdeg)
        bad("offset_ddeg", "must be within ±36000");
      break;
    case FaultKind::DuplicateId:
      if (!spec.servo) bad("servo", "duplicate_id needs a target servo");
      if (spec.as_id > kMaxId) bad("as", "an ID is 0..250");
      if (spec.as_id == *spec.servo) bad("as", "must differ from the servo's own ID");
      break;
    case FaultKind::DropReply:
    case FaultKind::TruncateReply:
    case FaultKind::Silent:
    case FaultKind::Block:
      break;
  }
}

}  // namespace lss::bus
