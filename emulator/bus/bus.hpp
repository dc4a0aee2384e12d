// The shared wire of one bus and everything on it: servos, their plant, the
// scheduler of virtual time. The io layer only calls this API; it never sees a
// servo. Time is an argument: nothing here reads a clock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "emulator/physics/plant.hpp"
#include "emulator/time.hpp"

namespace lss::servo {
class Servo;
class EepromStore;
}  // namespace lss::servo

namespace lss::bus {

/// Counters of the wire (GET /v1/bus).
struct BusCounters {
  std::uint64_t bytes_in = 0;        ///< host → servos
  std::uint64_t bytes_out = 0;       ///< servos → host
  std::uint64_t frames_in = 0;       ///< frames decoded at the host's baud
  std::uint64_t replies_out = 0;     ///< reply frames put on the wire
  std::uint64_t replies_dropped = 0; ///< by faults
  std::uint64_t replies_corrupted = 0;  ///< by faults or collisions
  std::uint64_t collisions = 0;      ///< overlapping transmissions
  std::uint64_t garbage_bytes = 0;   ///< bytes the parser discarded
};

/// Host-visible timing of the wire.
enum class Timing : std::uint8_t {
  Real,  ///< bytes take 10 bits / baud each way; replies wait the firmware latency
  Fast,  ///< no baud pacing, no firmware latency (ordering and boot delay kept)
};

/// One servo slot on the bus: the physical servo, whatever ID it is configured to.
struct ServoSlotConfig {
  std::uint8_t factory_id = 0;       ///< ID written to a fresh EEPROM
  std::string model = "LSS-ST1";     ///< LSS-ST1, LSS-HS1, LSS-HT1
  std::uint32_t serial = 0;          ///< unique, stable serial number (QN)
};

struct BusConfig {
  std::string name = "bus0";
  std::uint32_t baud = 115200;       ///< factory baud of fresh EEPROMs
  Timing timing = Timing::Real;
  TimeUs boot_delay_us = 1'250'000;
  TimeUs reply_latency_us = 150;     ///< firmware latency from a query's last byte to its reply's first
  std::vector<ServoSlotConfig> servos;
};

/// Callback receiving servo→host bytes at the virtual time they finish on the wire.
using OutputSink = std::function<void(std::span<const std::uint8_t> bytes, TimeUs at_us)>;

class Bus {
 public:
  /// The plant has one joint per servo slot, in slot order. The store holds EEPROMs.
  Bus(BusConfig config, std::unique_ptr<physics::Plant> plant, servo::EepromStore& store, TimeUs now_us = 0);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Bytes a host wrote at now_us at host_baud. They arrive one by one at wire
  /// speed (after any bytes still in flight from the host).
  void host_write(std::span<const std::uint8_t> bytes, TimeUs now_us, std::uint32_t host_baud);

  /// Runs everything due up to and including now_us: byte arrivals, frame
  /// handling, physics periods, servo timers, reply bytes (through the sink).
  void advance_to(TimeUs now_us);

  /// The time of the next thing that will happen without new input, or kNever.
  /// Physics makes this at most one period away while any servo is powered.
  TimeUs next_event_us() const;

  /// Where reply bytes go (every endpoint sees every reply: the io layer fans out).
  void set_output_sink(OutputSink sink);

  const BusConfig& config() const;
  const BusCounters& counters() const;
  std::size_t servo_count() const;
  servo::Servo& servo(std::size_t slot);
  physics::Plant& plant();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lss::bus
