// Fault injection on a bus: what the control API and scenario files add and
// remove. Each kind is applied where it belongs (wire, addressing, physics,
// thermal); random choices use the bus's seeded generator, so runs repeat.
// The fault-kind table below is the one description of every kind and of its
// parameters (name, type, unit, range, required or default): the engine's
// validation, the JSON API, `lss-emu ctl kinds`, scenario files, the
// transcript runner and the docs' list of kinds all read it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emulator/bus/limits.hpp"
#include "emulator/time.hpp"
#include "protocol/parameter_table.hpp"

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

/// The highest ID a servo on a bus can have: what CID stores (the parameter
/// table's id row; 254 is broadcast).
inline constexpr std::uint8_t kMaxServoId =
    static_cast<std::uint8_t>(protocol::kParams[protocol::param_index("id")].max);

struct FaultSpec {
  FaultKind kind = FaultKind::DropReply;
  std::optional<std::uint8_t> servo;  ///< target servo by ID; nullopt: the whole bus
  double probability = 1.0;           ///< per reply (reply kinds), per frame (silent); 1.0 otherwise
  std::optional<TimeUs> duration_us;  ///< nullopt: until removed
  // Parameters (those of the kind are used; validated by validate_fault_spec).
  std::int32_t bit_flips = 1;
  std::int32_t delay_ms = 0;
  std::int32_t bytes_per_s = 0;
  std::int32_t torque_mnm = 0;
  double watts = 0.0;
  std::int32_t offset_ddeg = 0;
  std::uint8_t as_id = 0;
};

/// What a kind acts on (docs, `ctl kinds`).
enum class FaultActsOn : std::uint8_t { Reply, Wire, Addressing, Physics, Thermal };
std::string_view acts_on_name(FaultActsOn on);

/// Whether a kind takes a target servo.
enum class FaultServo : std::uint8_t {
  Optional,   ///< one servo, or the whole bus when omitted
  Required,   ///< one servo (duplicate_id)
  Forbidden,  ///< the whole bus only (noise is on the shared line)
};

/// One parameter: a kind's own (`delay_ms`, ...) or one every kind has
/// (`servo`, `probability`, `duration_ms`). Ranges are inclusive.
struct FaultParam {
  std::string_view name;     ///< JSON / TOML / transcript field name
  bool integer;              ///< an integer (else any finite number)
  std::string_view unit;     ///< unit as the docs print it
  double min;
  double max;                ///< ignored when max_is_line_capacity
  bool max_is_line_capacity; ///< the upper bound is baud/10: bytes per second the line carries (8N1)
  bool required;             ///< must be given (else default_value, or absent when it has none)
  std::optional<double> default_value;
  std::string_view doc;      ///< one line
  /// Reads / writes the parameter in a spec (kinds' own parameters; null for the common ones).
  double (*get)(const FaultSpec&);
  void (*set)(FaultSpec&, double);
};

/// One row of the fault-kind table.
struct FaultKindInfo {
  FaultKind kind;
  std::string_view name;     ///< "drop_reply", ...
  FaultActsOn acts_on;
  bool per_event;            ///< `probability` applies (per reply / frame); else a steady condition (must be 1)
  FaultServo servo;
  std::span<const FaultParam> params;  ///< the kind's own parameters
  std::string_view doc;      ///< one line: what the host sees
};

/// Every kind, in FaultKind order.
std::span<const FaultKindInfo> fault_kinds();
/// The row of a kind by name, or nullptr.
const FaultKindInfo* find_fault_kind(std::string_view name);
/// The row of a kind.
const FaultKindInfo& fault_kind_info(FaultKind kind);
/// Name used by the API and scenario files ("drop_reply", ...).
std::string_view fault_kind_name(FaultKind kind);
std::optional<FaultKind> fault_kind_from_name(std::string_view name);

/// The parameters every kind has: servo, probability, duration_ms.
std::span<const FaultParam> common_fault_params();
const FaultParam& servo_param();
const FaultParam& probability_param();
const FaultParam& duration_param();
/// The parameter of that name among the kind's own, or nullptr.
const FaultParam* find_fault_param(const FaultKindInfo& kind, std::string_view name);
/// True when some kind has a parameter of that name.
bool is_fault_param_name(std::string_view name);

/// Inclusive bounds of a parameter on a bus at `bus_baud`.
struct FaultLimits {
  double min;
  double max;
};
FaultLimits fault_param_limits(const FaultParam& param, std::uint32_t bus_baud);
/// The range as the docs print it: "1..64", "-100000..100000", "1..baud/10".
std::string fault_param_range_text(const FaultParam& param);

/// Throws FieldError(param.name, "must be between A and B") when `value`
/// is outside the parameter's limits on a bus at `bus_baud`.
void check_fault_param(const FaultParam& param, double value, std::uint32_t bus_baud);

/// Checks a spec against the table: the common fields' ranges, the kind's
/// servo rule and probability rule, its parameters' ranges, and that a
/// duplicate_id alias differs from the servo's ID. Throws FieldError.
/// Whether the target servo exists is checked by Bus::add_fault.
void validate_fault_spec(const FaultSpec& spec, std::uint32_t bus_baud);

/// Every kind, in enumeration order (docs, API listings).
std::span<const FaultKind> all_fault_kinds();

/// The fault-kind table as Markdown (README.md and docs/control-api.md hold
/// this text; `lss-emu ctl kinds --markdown` prints it).
std::string fault_kinds_markdown();

struct ActiveFault {
  std::string id;      ///< "f1", "f2", ...
  FaultSpec spec;
  TimeUs added_us = 0;
  std::optional<TimeUs> expires_us;
};

}  // namespace lss::bus
