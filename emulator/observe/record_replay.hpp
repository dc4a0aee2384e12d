// `lss-emu replay FILE`: rebuilds the recorded buses from the record's header
// (options, seed, EEPROMs, MJCF), feeds them the recorded inputs at their
// virtual times with no host attached, and checks that the servo→host bytes
// come out exactly as recorded (docs/replay.md).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/observe/record_format.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::observe {

/// How fast virtual time runs against the wall clock.
struct ReplayPace {
  double speed = 1.0;                ///< 2: twice real time
  bool as_fast_as_possible = false;  ///< no waiting at all
};

/// The first servo→host byte that differs from the record.
struct Divergence {
  std::size_t bus = 0;
  std::uint64_t byte_index = 0;      ///< from 0, in the bus's output stream
  std::string what;                  ///< one line
};

/// The recorded buses, rebuilt and driven by the recorded inputs.
class Replayer {
 public:
  /// Builds every bus (virtual time 0). Throws std::runtime_error with one line
  /// when the header cannot be turned into buses (a bad model, a bus count that
  /// does not match).
  explicit Replayer(const Record& record);
  ~Replayer();
  Replayer(const Replayer&) = delete;
  Replayer& operator=(const Replayer&) = delete;

  std::size_t bus_count() const { return runs_.size(); }
  bus::Bus& bus(std::size_t index);
  /// Called with every servo→host byte run of a bus (replay's --output).
  void on_output(std::function<void(std::size_t bus, std::span<const std::uint8_t>, TimeUs)> fn) {
    on_output_ = std::move(fn);
  }

  /// Runs every bus to its recorded end, paced as asked.
  void run(const ReplayPace& pace);

  /// Servo→host bytes the replay produced on bus `index`, and their CRC-32.
  std::uint64_t out_bytes(std::size_t index) const;
  std::uint32_t out_crc32(std::size_t index) const;
  /// The first difference from the record, if any (bytes, times, a fault id).
  const std::optional<Divergence>& divergence() const { return divergence_; }

 private:
  struct Run;
  void apply(Run& run, const RecordEvent& e);
  void compare_output(Run& run, std::span<const std::uint8_t> bytes, TimeUs at_us);
  /// Keeps the first divergence; `byte_index` defaults to the bytes replayed so far.
  void diverged(const Run& run, const std::string& what, std::optional<std::uint64_t> byte_index = std::nullopt);

  const Record& record_;
  std::vector<std::unique_ptr<Run>> runs_;
  std::function<void(std::size_t, std::span<const std::uint8_t>, TimeUs)> on_output_;
  std::optional<Divergence> divergence_;
};

/// `lss-emu replay ...` (argv[1] == "replay"): parses its options, replays,
/// prints "replay: output identical (...)" and returns 0; 1 on a divergence;
/// 2 on a bad option or a damaged record (one line naming the byte offset).
int run_replay_command(int argc, const char* const* argv);

}  // namespace lss::observe
