// Named limits of what the outside may ask of a bus, and the one error that
// names the offending field. The environment's ranges live here (the API,
// scenario files and the config file all check them); the fault kinds' ranges
// are in the fault-kind table (faults.hpp). Implemented in faults.cpp.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lss::bus {

/// A value the engine, the API, a scenario or a config file refuses. what() is
/// "<field>: <reason>"; callers that print "field 'x': ..." use field() and reason().
class FieldError : public std::invalid_argument {
 public:
  FieldError(std::string field, std::string reason)
      : std::invalid_argument(field + ": " + reason), field_(std::move(field)), reason_(std::move(reason)) {}
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string field_;
  std::string reason_;
};

/// An inclusive integer range of a named setting.
struct IntRange {
  std::string_view name;  ///< field / key name
  std::string_view unit;  ///< as the docs print it
  std::int32_t min;
  std::int32_t max;
  constexpr bool contains(std::int64_t v) const { return v >= min && v <= max; }
};

/// Supply voltage of a bus: a dead supply up to twice the LSS's 12 V maximum.
inline constexpr IntRange kSupplyMvRange{"supply_mv", "mV", 0, 24000};
/// Ambient temperature of a bus: −40 °C to 125 °C, in tenths of °C.
inline constexpr IntRange kAmbientDcRange{"ambient_dc", "0.1 °C", -400, 1250};

/// "must be between MIN and MAX" (integers print without decimals).
std::string between_text(double min, double max, bool integer);
/// Throws FieldError(field, between_text(...)) when value is outside [min, max] or not finite.
void check_range(std::string_view field, double value, double min, double max, bool integer);
/// check_range over an IntRange.
void check_range(const IntRange& range, double value);

}  // namespace lss::bus
