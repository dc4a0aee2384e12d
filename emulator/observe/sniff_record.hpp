// One line of the sniffer (docs/observability.md "Sniffer"): a frame in either
// direction or an event of the bus, flattened and owned, so it can cross to a
// writer thread or an HTTP stream. Written as a JSON line or as an aligned
// human-readable line; JSON lines parse back (`lss-emu sniff FILE`).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "emulator/time.hpp"

namespace lss::observe {

/// What a sniffer line reports. Host and Servo are frames ("dir"); the rest are
/// events ("event": the name of the kind).
enum class SniffKind : std::uint8_t {
  Host,          ///< a frame the host wrote
  Servo,         ///< a reply a servo put on the wire
  Collision,     ///< transmissions overlapped: `ids`, `noise`
  Garbage,       ///< a run of `bytes` discarded host bytes
  Fault,         ///< fault `fault` of `fault_kind` acted on the reply `raw` of servo `id`
  FaultAdded,    ///< fault `fault` of `fault_kind` on servo `id` (none: the bus)
  FaultExpired,
  FaultRemoved,
  Power,         ///< servo `id` powered `on`
  Boot,          ///< servo `id` listens (`rc`: in RC mode)
  SafeMode,      ///< servo `id` entered safe mode for `reason`
  Dropped,       ///< `bytes` sniffer lines were lost (the writer could not keep up)
};

/// The name in the JSON "event" field ("collision", ...); "host"/"servo" for frames.
std::string_view sniff_kind_name(SniffKind kind);

/// What Q1 answers, in words ("temperature limit").
std::string_view safe_reason_text(std::int32_t reason);

struct SniffRecord {
  SniffKind kind = SniffKind::Host;
  TimeUs t_us = 0;                      ///< virtual time (see docs for each kind)
  std::int64_t wall_us = 0;             ///< wall clock, µs since the Unix epoch
  std::string bus;
  std::optional<int> id;                ///< frame ID / the servo concerned
  std::string cmd;                      ///< frames: command letters
  std::optional<std::int64_t> value;    ///< frames: numeric value
  std::string value_text;               ///< replies whose value is not a number ("LSS-ST1")
  std::string raw;                      ///< frames: bytes as on the wire; Fault: the reply as meant
  std::optional<TimeUs> latency_us;     ///< replies: start − the query's last byte
  std::optional<int> broadcast_slot;    ///< replies: the broadcast slot (SLOT) it answered in; none: not a slot answer
  std::vector<int> ids;                 ///< Collision: the servos
  bool noise = false;                   ///< Collision: a noise byte was involved
  std::uint64_t bytes = 0;              ///< Garbage: bytes; Dropped: lines
  std::string fault;                    ///< fault kinds: "f3"
  std::string fault_kind;               ///< fault kinds: "heat"
  bool on = false;                      ///< Power
  bool rc = false;                      ///< Boot
  std::int32_t reason = 0;              ///< SafeMode
};

/// `{"t_us": ..., "wall": "...", "bus": "bus0", "dir": "host", ...}` without a newline.
std::string to_json_line(const SniffRecord& r);
/// `   12.345678 bus0 host→ #5QD`, without a newline.
std::string to_text_line(const SniffRecord& r);
/// Parses a line written by to_json_line; nullopt (and `error` set) when it is not one.
std::optional<SniffRecord> parse_json_line(std::string_view line, std::string* error = nullptr);

/// ISO-8601 UTC with microseconds: "2026-12-14T23:49:50.123456Z".
std::string iso8601_utc(std::int64_t wall_us);

/// Splits a reply text "*5QD1443\r" whose letters are `cmd` into the value:
/// a number when it is one, else the text ("LSS-ST1"); both empty when none.
void decode_reply_value(std::string_view text, std::string_view cmd, std::optional<std::int64_t>& value,
                        std::string& value_text);

}  // namespace lss::observe
