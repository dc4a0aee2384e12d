// `--record FILE`: a tap on each bus that writes, in virtual time, every input
// the bus takes from outside (host bytes with their baud, power, environment,
// external torque, faults, stored mode: whoever calls — endpoints, control
// API, scenario) and every servo→host byte run, after a header holding the
// options, the seed and each servo's EEPROM at the start. Lines are written by
// a thread of their own; the I/O thread only formats them (docs/replay.md).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/observe/record_format.hpp"

namespace lss::observe {

class Recorder {
 public:
  /// Creates (truncates) `path`. Throws std::runtime_error "record = PATH: reason".
  explicit Recorder(const std::string& path);
  /// Stops the writer after what was queued; without finish() the file has no
  /// end line, and replay refuses it as truncated.
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Adds a bus (in configuration order) before start(). `info` names it and
  /// holds its servos' EEPROMs as they were before the bus was built.
  void add_bus(bus::Bus& bus, RecordedBus info);
  /// Writes the header and starts tapping every added bus.
  void start(const nlohmann::json& options, std::uint64_t seed, const std::string& created);
  /// Writes the end line (each bus's time now, its output count and CRC),
  /// closes the file and stops tapping. Returns "" or what went wrong writing.
  std::string finish();

  /// Servo→host bytes recorded so far on bus `index` and their CRC-32.
  std::uint64_t out_bytes(std::size_t index) const;
  std::uint32_t out_crc32(std::size_t index) const;

 private:
  struct Tap;
  void write(std::string body);
  void run_writer();
  void stop_writer();

  std::string path_;
  std::FILE* file_ = nullptr;
  RecordHeader header_;
  std::vector<std::unique_ptr<Tap>> taps_;
  std::string chain_;
  std::uint64_t lines_ = 0;
  bool started_ = false;
  bool finished_ = false;

  // The writer thread and its queue (bounded: the I/O thread waits when the disk falls far behind).
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string queue_;
  bool stop_ = false;
  std::string error_;
  std::thread writer_;
};

}  // namespace lss::observe
