// The JSON side of the control plane: servo state, faults, counters and the
// environment to JSON, and request bodies (faults, power, environment) from
// JSON, validated with errors that name the offending field. Pure: no I/O.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "emulator/bus/faults.hpp"
#include "emulator/control/target.hpp"

namespace lss::control {

using Json = nlohmann::json;

/// A request body the client got wrong: HTTP 400 {"error": what()}.
/// `field` names the offending field ("" for the body as a whole).
class RequestError : public std::runtime_error {
 public:
  RequestError(std::string field, const std::string& message)
      : std::runtime_error(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// Parses a JSON text (bounded nesting depth); throws RequestError on bad JSON.
Json parse_body(std::string_view text);

/// The one rule of every request body (every endpoint, every scenario action):
/// `body` is a JSON object and each of its keys is one of `known` or `extra`;
/// the first other key is a RequestError naming it and listing `known`.
void require_fields(const Json& body, std::span<const std::string_view> known,
                    std::span<const std::string_view> extra = {});

/// The body of POST /v1/faults (also a scenario's fault entry, `extra_fields`
/// are further keys the caller allows and handles itself), checked against the
/// fault-kind table for a bus at `bus_baud`. Throws RequestError.
bus::FaultSpec parse_fault_spec(const Json& body, std::uint32_t bus_baud,
                                std::span<const std::string_view> extra_fields = {});
/// {"action": "off"|"on"|"cycle"} (`field` names the key; `extra_fields` are further
/// keys the caller allows and handles itself). Throws RequestError.
PowerAction parse_power_action(const Json& body, std::string_view field = "action",
                               std::span<const std::string_view> extra_fields = {});
/// {"mode": "serial" | "rc_position" | "rc_wheel"} → 0, 1, 2 (the CRC values).
std::int32_t parse_servo_mode(const Json& body);
/// The name of a mode (0, 1, 2, as CRC numbers them): the one vocabulary of
/// "mode" in requests, servo state and logs.
std::string_view servo_mode_name(std::int32_t rc_mode);
/// "off", "booting", "serial", "rc", "firmware_update".
std::string_view power_state_name(servo::PowerState state);
/// "field '<field>': <reason>", the form of every 400 message naming a field.
std::string field_message(std::string_view field, std::string_view reason);
/// {"supply_mv": n, "ambient_dc": n}, at least one, within bus::kSupplyMvRange
/// and bus::kAmbientDcRange. Throws RequestError.
EnvironmentChange parse_environment(const Json& body, std::span<const std::string_view> extra_fields = {});

/// The longest line POST /v1/console takes (the "\r" it may add not counted).
inline constexpr std::size_t kMaxConsoleLineBytes = 256;
/// {"line": "#1QD"}: printable ASCII (and \r, \n), 1..256 bytes; returns it
/// with "\r" appended unless it ends in \r or \n. Throws RequestError.
std::string parse_console_line(const Json& body);

std::string_view power_action_name(PowerAction action);

/// A servo as GET /v1/servos/{id} shows it; `brief` leaves out "session" and "eeprom".
Json to_json(const ServoView& servo, bool brief = false);
Json to_json(const bus::ActiveFault& fault, TimeUs now_us);
Json to_json(const bus::BusCounters& counters);
Json to_json(const Environment& env);
/// GET /v1/bus: name, baud, servo count, counters, environment, fault count, real-time figures.
Json bus_json(ControlTarget& bus);

/// Serialises for the wire; invalid UTF-8 from clients is replaced, never thrown on.
std::string dump(const Json& j);

/// Printable, bounded form of untrusted text for a log line.
std::string escape_for_log(std::string_view text, std::size_t max_len = 64);

}  // namespace lss::control
