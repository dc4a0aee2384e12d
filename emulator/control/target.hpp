// What the control plane needs from one bus, as a small interface: the HTTP
// API, the scenario runner and their unit tests all talk to a ControlTarget.
// bus_target.hpp adapts a real lss::bus::Bus; tests use a fake. The interface
// carries no clock: the caller passes `now_us` (virtual time of the bus).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/faults.hpp"
#include "emulator/observe/real_time.hpp"
#include "emulator/physics/world.hpp"
#include "emulator/servo/servo.hpp"
#include "emulator/time.hpp"

namespace lss::control {

/// The state of one servo as the control API reports it (GET /v1/servos/{id}):
/// the servo's snapshot and its position on the bus (stable; the ID may change).
struct ServoView : servo::ServoSnapshot {
  std::size_t slot = 0;
};

using bus::Environment;
using bus::PowerAction;

/// The environment of a bus (PUT /v1/environment); absent fields are left alone.
struct EnvironmentChange {
  std::optional<std::int32_t> supply_mv;
  std::optional<std::int32_t> ambient_dc;
};

/// How the daemon keeps real time on a bus (GET /v1/bus "real_time"). Reply
/// byte lateness: when the daemon handed a servo→host byte to the endpoints
/// minus when it finished on the modelled wire, i.e. what the emulator adds.
struct RealTimeReport : observe::RealTimeCounters {
  std::uint64_t reply_bytes = 0;   ///< bytes the lateness figures cover
  TimeUs reply_byte_late_p50_us = 0;
  TimeUs reply_byte_late_p90_us = 0;
  TimeUs reply_byte_late_p99_us = 0;
  TimeUs reply_byte_late_max_us = 0;
};

/// A request the target refused for a reason the client can fix (becomes HTTP 400).
class TargetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One bus as seen by the control plane. Every call happens on the bus's own
/// thread (the daemon's io_context), so implementations need no locking.
class ControlTarget {
 public:
  virtual ~ControlTarget() = default;

  /// The bus name ("bus0"), used in /v1/buses/{name}/...
  virtual std::string name() const = 0;
  /// Brings the bus up to date with the daemon's clock and returns that time.
  /// Fakes in tests return their virtual time.
  virtual TimeUs sync_now_us() = 0;

  virtual std::uint32_t baud() const = 0;
  virtual bus::BusCounters counters() const = 0;

  /// Every servo, in slot order.
  virtual std::vector<ServoView> servos() const = 0;
  /// Every servo without its session and EEPROM maps (cheaper: the event stream).
  virtual std::vector<ServoView> servos_brief() const { return servos(); }
  /// How many servo slots (cheap: no snapshots).
  virtual std::size_t servo_count() const { return servos().size(); }
  /// The slot of the servo answering to `id` now, or nullopt.
  virtual std::optional<std::size_t> slot_of(std::uint8_t id) const = 0;
  /// The state of one slot.
  virtual ServoView servo(std::size_t slot) const = 0;

  virtual void power(std::size_t slot, PowerAction action, TimeUs now_us) = 0;
  /// The button menu's mode choice (the emulator has no button): stores the
  /// operating mode in EEPROM (0 serial, 1 RC position, 2 RC wheel), in force
  /// from the next power-on or RESET (POST /v1/servos/{id}/mode).
  virtual void set_stored_mode(std::size_t slot, std::int32_t rc_mode, TimeUs now_us) = 0;

  virtual Environment environment() const = 0;
  virtual void set_environment(const EnvironmentChange& change, TimeUs now_us) = 0;

  /// Adds a fault; throws TargetError when the engine refuses the spec.
  virtual bus::ActiveFault add_fault(const bus::FaultSpec& spec, TimeUs now_us) = 0;
  /// False when no active fault has that id.
  virtual bool remove_fault(const std::string& fault_id, TimeUs now_us) = 0;
  /// Returns how many were removed.
  virtual std::size_t clear_faults(TimeUs now_us) = 0;
  /// Active faults (expired ones are gone), in the order they were added.
  virtual std::vector<bus::ActiveFault> faults() const = 0;

  /// Bytes onto the bus's host line as a host would write them at now_us
  /// (POST /v1/console): the servos hear them, every endpoint gets the replies.
  virtual void host_write(std::span<const std::uint8_t> bytes, TimeUs now_us) = 0;

  /// Real-time figures of the daemon's driver; nullopt in virtual time (tests).
  virtual std::optional<RealTimeReport> real_time() const { return std::nullopt; }

  /// The bus's world: bodies and geoms (fixed), nullptr under kinematic physics.
  virtual const physics::WorldGeometry* world() const { return nullptr; }
  /// Every body's pose after the last physics step (waits for a step in flight).
  virtual physics::BodyPoses body_poses() const { return {}; }
};

}  // namespace lss::control
