// Golden transcripts (tests/transcripts/*.lss, format in its README.md): a
// parser for the files and a runner that plays one through a Bus with a
// MemoryEepromStore and the KinematicPlant, in virtual time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/time.hpp"

namespace lss::transcript {

/// The header of a transcript: how the bus is set up.
struct Setup {
  std::vector<std::uint8_t> servo_ids{0};  ///< factory IDs, one per slot, in slot order
  std::string model = "LSS-ST1";
  std::uint32_t baud = 115200;
  bus::Timing timing = bus::Timing::Real;
  TimeUs boot_delay_us = 1'250'000;
  TimeUs latency_us = 150;
  std::uint64_t seed = bus::kDefaultSeed;
};

/// One line after the header.
struct Step {
  enum class Kind {
    Send,        ///< host writes `text`
    Baud,        ///< host switches to `number` baud
    Expect,      ///< next output equals `text` by cursor + within_us (and not before cursor + after_us)
    ExpectPrefix,  ///< next reply (through its '\r') starts with `text`, by cursor + within_us
    ExpectGarbage,  ///< some output arrives by cursor + within_us that is not well-formed replies
    Silence,     ///< nothing arrives up to cursor + within_us
    Counter,     ///< bus counter `name` `op` `number`
    Power,       ///< slot `number` power `text` (off/on/cycle)
    Fault,       ///< add a fault: `text` is "kind key=value ..."
    ClearFaults, ///< remove every fault
    Restart,     ///< re-create the bus from the same EEPROM store
    Supply,      ///< supply voltage `number` mV
  };
  Kind kind = Kind::Send;
  int line = 0;
  std::optional<TimeUs> at_us;  ///< set for lines that start with @ (moves the cursor)
  std::string text;
  std::int64_t number = 0;
  std::string name;
  std::string op;
  TimeUs within_us = 0;
  TimeUs after_us = 0;
};

struct Transcript {
  std::filesystem::path file;
  std::string description;  ///< the first comment line
  Setup setup;
  std::vector<Step> steps;
};

/// Parses a transcript; throws std::runtime_error("file:line: ...") on a bad line.
Transcript parse(const std::filesystem::path& file);
Transcript parse_text(const std::string& text, const std::filesystem::path& name);

/// Runs it; returns "" on success, else a report with expected vs got and timestamps.
std::string run(const Transcript& t);

/// Plays only the host's side of it (writes, baud changes, power, faults,
/// restarts, supply, at their times) under `timing`, expectations unchecked,
/// and returns every byte the host receives up to the end of the last
/// expectation's window plus the tail (the same end under both timings).
std::string play_output(const Transcript& t, bus::Timing timing);

/// Every byte string the host sends in a transcript (for coverage checks).
std::vector<std::string> host_texts(const Transcript& t);

/// Printable form of bytes: \r, \n, \xHH escapes.
std::string escape(const std::string& bytes);

}  // namespace lss::transcript
