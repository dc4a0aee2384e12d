// The record file of `--record FILE` / `lss-emu replay FILE` (docs/replay.md):
// JSON lines, each ending in a CRC-32 chained to the previous line's, so a
// damaged, reordered, cut or truncated record is refused with the byte offset
// of the first bad line. This file has the in-memory model, the encoder of a
// line and the reader of a whole file; nothing here touches a bus.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/faults.hpp"
#include "emulator/servo/eeprom.hpp"
#include "emulator/time.hpp"

namespace lss::observe {

/// Version of the record format written by this build (the header's "version").
inline constexpr int kRecordVersion = 1;
/// The header's "format".
inline constexpr std::string_view kRecordFormat = "lss-emu-record";

/// CRC-32 (IEEE 802.3, zlib's crc32: Python's zlib.crc32 gives the same), continued from `crc`.
std::uint32_t crc32(std::string_view data, std::uint32_t crc = 0);
std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc = 0);
/// "1a2b3c4d": 8 lower-case hex digits.
std::string hex8(std::uint32_t v);

/// Bytes as a pure-ASCII JSON string literal (quotes included): printable
/// ASCII as is, `\r` `\n` `\t` `\"` `\\` escaped, every other byte as \u00XX.
/// (The writer is append_bytes_json, json_bytes.hpp, which the sniffer uses too.)
std::string bytes_json(std::span<const std::uint8_t> bytes);
/// The inverse on a parsed JSON string: each code point must be < 256.
/// nullopt when one is not.
std::optional<std::string> bytes_from_json_string(std::string_view utf8);

/// What a servo's EEPROM held when the bus was built (nullopt: factory fresh).
struct RecordedEeprom {
  std::uint32_t serial = 0;
  std::optional<servo::EepromImage> image;
};

/// One bus of the header.
struct RecordedBus {
  std::string name;
  std::vector<RecordedEeprom> eeproms;  ///< one per slot, in slot order
  std::string mjcf_text;                ///< the user's MJCF file as it was (empty: generated model)
};

/// The first line: everything needed to build the buses again.
struct RecordHeader {
  int version = kRecordVersion;
  std::string created;                  ///< wall clock at the start, ISO-8601 UTC (information only)
  std::uint64_t seed = 0;
  nlohmann::json options;               ///< the effective options (record_options.hpp)
  std::vector<RecordedBus> buses;
};

/// One line after the header: a bus input, or servo→host bytes the bus emitted.
struct RecordEvent {
  TimeUs t_us = 0;
  std::size_t bus = 0;
  bool output = false;                  ///< true: `bytes` finished on the servo→host line at t_us
  bus::InputKind kind = bus::InputKind::HostWrite;  ///< when !output
  std::string bytes;                    ///< HostWrite and output
  std::uint32_t baud = 0;
  std::size_t slot = 0;
  bus::PowerAction power = bus::PowerAction::On;
  std::int32_t value = 0;
  double torque_mnm = 0.0;
  bus::FaultSpec fault;
  std::string fault_id;
};

/// What each bus ended with (the last line).
struct RecordedEnd {
  TimeUs end_us = 0;                    ///< virtual time the bus reached at shutdown
  std::uint64_t out_bytes = 0;          ///< servo→host bytes emitted
  std::uint32_t out_crc32 = 0;          ///< CRC-32 of those bytes
};

/// A whole record, read and checked.
struct Record {
  RecordHeader header;
  std::vector<RecordEvent> events;
  std::vector<RecordedEnd> ends;        ///< one per bus
};

/// A record that cannot be used; what() is one line naming the file and byte offset.
class RecordError : public std::runtime_error {
 public:
  RecordError(std::size_t offset, const std::string& what);
  /// Byte offset (from 0) of the first byte of the offending line or value.
  std::size_t offset() const { return offset_; }

 private:
  std::size_t offset_;
};

/// The JSON of each kind of line, without the "crc" member.
nlohmann::ordered_json header_json(const RecordHeader& header);
nlohmann::ordered_json event_json(const RecordEvent& event);
/// Same for a bus input as the bus announces it (no copy of the bytes).
std::string input_line_body(const bus::BusInput& input, TimeUs at_us, std::size_t bus_index);
/// Servo→host bytes as a line body.
std::string output_line_body(std::span<const std::uint8_t> bytes, TimeUs at_us, std::size_t bus_index);
nlohmann::ordered_json end_json(const std::vector<RecordedEnd>& ends, std::uint64_t lines);

/// Appends the "crc" member to a line body (a JSON object's text) and the
/// newline: crc = CRC-32 of (previous line's crc as 8 hex digits, empty for
/// the first line) followed by the body. `chain` holds the previous crc's
/// hex digits ("" before the header) and is updated to the new one.
std::string seal_line(std::string_view body, std::string& chain);

/// Parses and checks a record held in memory. Throws RecordError.
Record parse_record(std::string_view text);
/// Reads and parses a file. Throws RecordError (offset 0 when unreadable).
Record read_record(const std::string& path);

}  // namespace lss::observe
