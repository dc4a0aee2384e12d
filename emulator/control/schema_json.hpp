// The tables the dashboard builds its forms and labels from, as JSON, each
// generated from its one table: GET /v1/fault-kinds (bus/faults.cpp kKinds)
// and GET /v1/schema (Q statuses, Q1 safe-mode reasons and LED colours from
// protocol/vocabulary.hpp, parameters from protocol/parameter_table.hpp kParams).
#pragma once

#include <cstdint>

#include "emulator/control/json.hpp"

namespace lss::control {

/// [{"kind","acts_on","servo","per_event","doc","params":[{"name","type","unit","min","max","default","required","doc"}]}]
/// with each range as it applies on a bus at `bus_baud`.
Json fault_kinds_json(std::uint32_t bus_baud);

/// {"statuses","safe_mode_reasons","led_colors","parameters","modes"}.
Json schema_json();

}  // namespace lss::control
