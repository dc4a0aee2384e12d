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
#include <string_view>
#include <vector>

#include "emulator/bus/events.hpp"
#include "emulator/bus/faults.hpp"
#include "emulator/physics/plant.hpp"
#include "emulator/time.hpp"

namespace lss::servo {
class Servo;
class EepromStore;
}  // namespace lss::servo

namespace lss::protocol {
struct Frame;
}  // namespace lss::protocol

namespace lss::bus {

/// Counters of the bus (GET /v1/bus "counters", /metrics, transcripts' `? COUNTER`).
/// Each has one row in kBusCounters below: its name and meaning are written once.
struct BusCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  std::uint64_t frames_in = 0;
  std::uint64_t replies_out = 0;
  std::uint64_t replies_dropped = 0;
  std::uint64_t replies_corrupted = 0;
  std::uint64_t collisions = 0;
  std::uint64_t garbage_bytes = 0;
  std::uint64_t replies_delayed = 0;
  std::uint64_t replies_truncated = 0;
  std::uint64_t noise_bytes = 0;
  std::uint64_t frames_unheard = 0;
  std::uint64_t physics_ticks = 0;
};

/// One counter: its name (JSON key; /metrics `lss_bus_<name>_total`), the field, what it counts.
struct BusCounterRow {
  std::string_view name;
  std::uint64_t BusCounters::*field;
  std::string_view help;
};

inline constexpr BusCounterRow kBusCounters[] = {
    {"bytes_in", &BusCounters::bytes_in, "Bytes the host sent to the servos."},
    {"bytes_out", &BusCounters::bytes_out, "Bytes the servos sent to the host (collisions and faults included)."},
    {"frames_in", &BusCounters::frames_in, "Frames decoded from the host's bytes."},
    {"replies_out", &BusCounters::replies_out, "Reply frames put on the wire."},
    {"replies_dropped", &BusCounters::replies_dropped, "Replies dropped by faults."},
    {"replies_corrupted", &BusCounters::replies_corrupted,
     "Replies corrupted by faults or collisions (each reply once)."},
    {"collisions", &BusCounters::collisions, "Overlapping transmissions on the servo line."},
    {"garbage_bytes", &BusCounters::garbage_bytes, "Host bytes the parser discarded."},
    {"replies_delayed", &BusCounters::replies_delayed, "Replies delayed by faults."},
    {"replies_truncated", &BusCounters::replies_truncated, "Replies truncated by faults."},
    {"noise_bytes", &BusCounters::noise_bytes, "Random bytes put on the line by noise faults."},
    {"frames_unheard", &BusCounters::frames_unheard, "Frames a servo missed (other baud, silent fault)."},
    {"physics_ticks", &BusCounters::physics_ticks, "Physics periods run (servo control laws and a plant step)."},
};

/// The row of a counter name, or nullptr.
constexpr const BusCounterRow* find_bus_counter(std::string_view name) {
  for (const auto& row : kBusCounters)
    if (row.name == name) return &row;
  return nullptr;
}

/// Bauds a bus and a servo accept: the protocol page's list plus 750000 and 921600 (firmware 370).
std::span<const std::uint32_t> supported_bauds();
bool is_supported_baud(std::uint32_t baud);

/// The seed used when none is given (--seed): every random choice repeats run to run.
inline constexpr std::uint64_t kDefaultSeed = 1;

/// Fast timing divides every wire duration by this factor: the byte times on
/// both lines, the firmware's reply latency and the QID<n> delay. At 115200 a
/// byte then takes 86.8 ns instead of 86.8 µs. Everything else keeps its real
/// duration: the boot silence, motion, physics, servo timers and the durations
/// of faults (expiry, delay_reply, the noise rate).
inline constexpr std::int64_t kFastTimingFactor = 1000;

/// Host-visible timing of the wire.
enum class Timing : std::uint8_t {
  Real,  ///< bytes take 10 bits / baud each way; replies wait the firmware latency
  /// Real timing with every wire duration divided by kFastTimingFactor: within
  /// what a host writes at once, the bytes, their order, the group-line
  /// serialisation and the collisions are those of real timing.
  Fast,
};

/// One servo slot on the bus: the physical servo, whatever ID it is configured to.
struct ServoSlotConfig {
  std::uint8_t factory_id = 0;       ///< ID written to a fresh EEPROM
  std::string model = "LSS-ST1";     ///< LSS-ST1, LSS-HS1, LSS-HT1
  std::uint32_t serial = 0;          ///< unique, stable serial number (QN); 0: derive_serial(bus name, slot)
};

/// The serial number of slot `slot` of a bus named `bus_name` when the
/// configuration gives none: 8 decimal digits, unique within a bus, stable
/// across restarts (a pure function of the name and the slot).
std::uint32_t derive_serial(std::string_view bus_name, std::size_t slot);

struct BusConfig {
  std::string name = "bus0";
  std::uint32_t baud = 115200;       ///< factory baud of fresh EEPROMs
  Timing timing = Timing::Real;
  TimeUs boot_delay_us = 1'250'000;
  TimeUs reply_latency_us = 150;     ///< firmware latency from a query's last byte to its reply's first
  std::vector<ServoSlotConfig> servos;
  std::uint64_t seed = kDefaultSeed; ///< seed of faults' random choices and of collision garbling
  std::int32_t supply_mv = 11100;    ///< initial supply voltage, pushed to the plant at creation
  std::int32_t ambient_dc = 250;     ///< initial ambient temperature (0.1 °C), pushed to the plant
};

/// Which line bytes travel on.
enum class Direction : std::uint8_t {
  HostToServos,  ///< the host's TX, every servo's RX
  ServosToHost,  ///< the shared servo TX line, the host's RX
};

/// What Bus::power does to a servo.
enum class PowerAction : std::uint8_t { Off, On, Cycle };

/// Kinds of input a bus takes from outside (host bytes and control actions).
enum class InputKind : std::uint8_t {
  HostWrite,       ///< bytes, baud
  Power,           ///< slot, power
  SupplyMv,        ///< value (mV)
  AmbientDc,       ///< value (0.1 °C)
  ExternalTorque,  ///< slot, torque_mnm
  AddFault,        ///< fault, fault_id (the id it got)
  RemoveFault,     ///< fault_id
  ClearFaults,     ///< nothing
  StoredRcMode,    ///< slot, value (0 serial, 1 RC position, 2 RC wheel)
};

/// One input from outside, announced to observers as it takes effect (after
/// the bus was advanced to its time): the same inputs at the same virtual
/// times reproduce a run exactly (record/replay). Fields not listed for the
/// kind are left at their defaults.
struct BusInput {
  InputKind kind = InputKind::HostWrite;
  std::span<const std::uint8_t> bytes{};
  std::uint32_t baud = 0;
  std::size_t slot = 0;
  PowerAction power = PowerAction::On;
  std::int32_t value = 0;
  double torque_mnm = 0.0;
  const FaultSpec* fault = nullptr;
  std::string_view fault_id{};
};

/// Kinds of bus events, as bits: what an observer wants (BusObserver::events).
using EventMask = std::uint16_t;
inline constexpr EventMask kByteEvents = 1u << 0;
inline constexpr EventMask kFrameEvents = 1u << 1;
inline constexpr EventMask kReplyEvents = 1u << 2;
inline constexpr EventMask kCollisionEvents = 1u << 3;
inline constexpr EventMask kGarbageEvents = 1u << 4;
inline constexpr EventMask kPowerEvents = 1u << 5;
inline constexpr EventMask kBootEvents = 1u << 6;
inline constexpr EventMask kSafeModeEvents = 1u << 7;
inline constexpr EventMask kFaultEvents = 1u << 8;
inline constexpr EventMask kPhysicsEvents = 1u << 9;
inline constexpr EventMask kInputEvents = 1u << 10;  ///< on_input: host bytes and control actions
inline constexpr EventMask kAllEvents = 0x7ff;

/// A tap on the bus (sniffer, trace, logs, record/replay, the control
/// layer). Every hook has an empty default and is called on the bus's thread,
/// at the virtual time of what it reports (events.hpp). The bus builds only
/// the events some registered observer wants: with none registered it does
/// no extra work. Observers may add or remove observers from inside a hook.
class BusObserver {
 public:
  virtual ~BusObserver() = default;
  /// The kinds this observer wants, read once by Bus::add_observer.
  virtual EventMask events() const { return kAllEvents; }
  /// Bytes at the virtual time they finished on their line (what the host
  /// receives, collisions and faults included, for ServosToHost).
  virtual void on_bytes(Direction /*dir*/, std::span<const std::uint8_t> /*bytes*/, TimeUs /*at_us*/) {}
  /// A frame decoded from the host's bytes.
  virtual void on_frame(const FrameEvent& /*event*/) {}
  /// A reply a servo queued (its start time is known then), or one a fault dropped.
  virtual void on_reply(const ReplyEvent& /*event*/) {}
  /// Two transmissions overlapped.
  virtual void on_collision(const CollisionEvent& /*event*/) {}
  /// A run of host bytes the parser discarded.
  virtual void on_garbage(const GarbageEvent& /*event*/) {}
  /// A servo was powered on or off.
  virtual void on_power(const PowerEvent& /*event*/) {}
  /// A servo's boot silence ended.
  virtual void on_boot(const BootEvent& /*event*/) {}
  /// A servo entered safe mode.
  virtual void on_safe_mode(const SafeModeEvent& /*event*/) {}
  /// A fault was added, expired or was removed.
  virtual void on_fault(const FaultEvent& /*event*/) {}
  /// A physics period ended.
  virtual void on_physics(const PhysicsEvent& /*event*/) {}
  /// An input from outside took effect at `at_us` (the bus's time after advancing to it).
  virtual void on_input(const BusInput& /*input*/, TimeUs /*at_us*/) {}
};

/// Environment shared by every servo of the bus.
struct Environment {
  std::int32_t supply_mv = 11100;  ///< the supply, before the plant's sag
  std::int32_t ambient_dc = 250;   ///< 0.1 °C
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

  /// A lower bound of when the next byte may leave for the host without new
  /// input, or kNever; at or after next_event_us(). Events before it (host
  /// bytes arriving, physics periods, servo timers) change state only, so a
  /// real-time driver may run them a little late without any byte leaving late.
  TimeUs next_output_us() const;

  /// The latest time in [from_us, from_us + within_us] at which a byte
  /// already on the line finishes (from_us when none does): where a driver
  /// that may hand bytes over up to within_us late wakes to take them all.
  TimeUs output_run_end_us(TimeUs from_us, TimeUs within_us) const;

  /// Host bytes written and not yet arrived at the servos: what an endpoint
  /// holds back by (io::HostLineGate). The bus itself never drops one.
  std::size_t host_bytes_in_flight() const;

  /// No host byte is in flight and no reply (or noise byte) is queued or being sent.
  bool wire_idle() const;

  /// A mark of the host bytes written so far: where the last of them ends on
  /// the host line (an opaque value for answered()).
  std::int64_t host_mark() const;
  /// Every query that ended on the host line at or before `mark` (host_mark()
  /// then) has been heard and every reply to it has left the wire: the bus has
  /// reached the mark and no such reply is queued, held or being sent. Replies
  /// to later bytes (other hosts') do not count. What the pty waits for after
  /// its last client closed (io::PtyEndpoint::set_mark_fn).
  bool answered(std::int64_t mark) const;

  /// Where reply bytes go (every endpoint sees every reply: the io layer fans out).
  void set_output_sink(OutputSink sink);

  const BusConfig& config() const;
  const BusCounters& counters() const;
  std::size_t servo_count() const;
  servo::Servo& servo(std::size_t slot);
  const servo::Servo& servo(std::size_t slot) const;
  physics::Plant& plant();
  /// The virtual time the bus has been advanced to.
  TimeUs now_us() const;

  /// Slots whose servo answers to `id` now (session ID or a duplicate_id
  /// alias); several when IDs are duplicated. 254 is not expanded.
  std::vector<std::size_t> slots_of_id(std::uint8_t id) const;

  /// Powers a servo off, on, or off-and-on at now_us (advances the bus to now_us
  /// first). Off cuts a reply it is sending; On starts the boot silence.
  void power(std::size_t slot, PowerAction action, TimeUs now_us);
  /// The same for every slot answering `id` now (slots_of_id); returns how many.
  std::size_t power_id(std::uint8_t id, PowerAction action, TimeUs now_us);
  bool powered(std::size_t slot) const;

  /// What the LSS button menu does, at now_us: stores the operating mode of a
  /// slot's servo (servo::Servo::set_stored_rc_mode).
  void set_stored_rc_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us);

  /// Environment, forwarded to the plant at now_us.
  void set_supply_mv(std::int32_t supply_mv, TimeUs now_us);
  void set_ambient_dc(std::int32_t ambient_dc, TimeUs now_us);
  const Environment& environment() const;

  /// A steady external torque on a joint outside any fault (adds to
  /// external_torque faults).
  void set_external_torque_mnm(std::size_t slot, double torque_mnm, TimeUs now_us);

  /// Adds a fault at now_us (see faults.hpp). The target servo is resolved by
  /// ID now, to every slot answering it. Throws std::invalid_argument naming
  /// the field ("probability: ...") when a parameter is out of range.
  ActiveFault add_fault(const FaultSpec& spec, TimeUs now_us);
  /// Removes a fault by id ("f3"); false when there is none.
  bool remove_fault(std::string_view id, TimeUs now_us);
  /// Removes every fault.
  void clear_faults(TimeUs now_us);
  /// The active faults, in the order they were added.
  std::vector<ActiveFault> faults() const;

  /// Registers a tap (not owned; must outlive the bus or be removed). A tap that
  /// wants power events and joins while the bus is still at its construction
  /// time hears then the power-on of every servo powered at construction.
  void add_observer(BusObserver* observer);
  void remove_observer(BusObserver* observer);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lss::bus
