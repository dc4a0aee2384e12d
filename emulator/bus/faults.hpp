// Fault injection on a bus: what the control API and scenario files add and
// remove. Each kind is applied where it belongs (wire, addressing, physics,
// thermal); random choices use the bus's seeded generator, so runs repeat.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emulator/time.hpp"

namespace lss::bus {

enum class FaultKind : std::uint8_t {
  DropReply,       ///< a reply is not sent
  CorruptReply,    ///< `bit_flips` random bits of a reply are flipped
  DelayReply,      ///< a reply leaves `delay_ms` later
  TruncateReply,   ///< a reply is cut short (its '\r' never arrives)
  Noise,           ///< random bytes on the line at `bytes_per_s`
  Silent,          ///< the servo hears nothing
  Block,           ///< the joint is locked: stall, current rises, status 8/9
  ExternalTorque,  ///< `torque_mnm` pushes the joint
  Heat,            ///< `watts` of extra heat into the case node
  EncoderOffset,   ///< the encoder reads `offset_ddeg` off
  DuplicateId,     ///< the servo also answers to ID `as`
};

/// Name used by the API and scenario files ("drop_reply", ...).
std::string_view fault_kind_name(FaultKind kind);
std::optional<FaultKind> fault_kind_from_name(std::string_view name);

struct FaultSpec {
  FaultKind kind = FaultKind::DropReply;
  std::optional<std::uint8_t> servo;  ///< target servo by ID; nullopt: the whole bus
  double probability = 1.0;           ///< per reply (reply kinds), per frame (silent); 1.0 otherwise
  std::optional<TimeUs> duration_us;  ///< nullopt: until removed
  // Parameters (those of the kind are used; validated by add_fault).
  std::int32_t bit_flips = 1;
  std::int32_t delay_ms = 0;
  std::int32_t bytes_per_s = 0;
  std::int32_t torque_mnm = 0;
  double watts = 0.0;
  std::int32_t offset_ddeg = 0;
  std::uint8_t as_id = 0;
};

/// Checks the parameters a kind uses (and that the others are left alone where
/// that matters). Throws std::invalid_argument whose message starts with the
/// field's name, e.g. "probability: must be within [0, 1]". Targets are
/// checked by Bus::add_fault (it knows the IDs on the bus).
void validate_fault_spec(const FaultSpec& spec, std::uint32_t bus_baud);

/// Every kind, in enumeration order (docs, API listings).
std::span<const FaultKind> all_fault_kinds();

struct ActiveFault {
  std::string id;      ///< "f1", "f2", ...
  FaultSpec spec;
  TimeUs added_us = 0;
  std::optional<TimeUs> expires_us;
};

}  // namespace lss::bus
