// One virtual LSS servo: the firmware's state machine. It owns no fd and reads
// no clock: the bus hands it frames and the physics period's sensor readings
// with explicit timestamps, and it hands back replies and drive commands.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "emulator/physics/plant.hpp"
#include "emulator/servo/eeprom.hpp"
#include "emulator/time.hpp"
#include "protocol/frame.hpp"
#include "protocol/reply.hpp"

namespace lss::servo {

/// Explicit power states of the firmware.
enum class PowerState : std::uint8_t {
  Off,             ///< no power: deaf, limp, draws nothing
  Booting,         ///< power-on or RESET: deaf for the boot delay
  Serial,          ///< normal operation in serial ("smart") mode
  Rc,              ///< RC mode (CRC1/CRC2 + RESET): ignores serial until reconfigured and power-cycled
  FirmwareUpdate,  ///< UPDATE + CONFIRM: silent until power-cycled
};

/// Fixed facts of one physical servo.
struct ServoIdentity {
  std::string model = "LSS-ST1";
  std::uint32_t serial = 0;
  std::uint8_t factory_id = 0;
  std::uint32_t factory_baud = 115200;
};

struct ServoTiming {
  TimeUs boot_delay_us = 1'250'000;
  TimeUs reply_latency_us = 150;  ///< from the end of a query to the earliest start of its reply
};

/// What a servo reports now, without its configuration: cheap enough for
/// every servo at every trace sample or metrics scrape.
struct ServoReadout {
  std::uint8_t id = 0;                  ///< session ID (the one it answers to now)
  std::uint32_t serial = 0;
  bool powered = false;
  PowerState power_state = PowerState::Off;
  std::int32_t rc_mode = 0;             ///< the mode in force, as CRC numbers it: 0 serial, 1 RC position, 2 RC wheel
  std::int32_t status = 0;              ///< 0–10, what Q would answer now
  std::int32_t safe_mode_reason = 0;    ///< 0–3, what Q1 would answer now
  std::int32_t position_ddeg = 0;       ///< QD: virtual position, user frame (origin, gyre)
  std::optional<std::int32_t> target_ddeg;  ///< QDT: none without a target
  std::int32_t velocity_ddeg_s = 0;     ///< QWD: instantaneous, user frame
  std::int32_t current_ma = 0;          ///< QC
  std::int32_t voltage_mv = 0;          ///< QV
  std::int32_t temperature_dc = 0;      ///< QT
  std::int32_t winding_dc = 0;          ///< the plant's winding temperature (0.1 °C), not queryable
  std::int32_t case_dc = 0;             ///< the plant's case temperature (0.1 °C), what QT reports
  std::int32_t led = 0;                 ///< session LED colour 0–7
  bool led_blinking = false;            ///< the CLB mask selects the present status (or safe mode)
  std::int32_t blink = 0;               ///< session LED blinking mask (LB, 0-63)
};

/// Everything the control API shows about one servo (GET /v1/servos/{id}):
/// the readout, the model and the configuration.
struct ServoSnapshot : ServoReadout {
  std::string model;
  std::map<std::string, std::int32_t> session;  ///< session configuration values, by EEPROM key
  std::map<std::string, std::int32_t> eeprom;   ///< stored configuration values
};

/// What the firmware announces as it happens (Servo::set_event_hook).
struct ServoEvent {
  enum class Kind : std::uint8_t {
    BootEnded,        ///< the boot silence ended: listening (or in RC mode)
    SafeModeEntered,  ///< a protection limit tripped
  };
  Kind kind = Kind::BootEnded;
  TimeUs at_us = 0;
  std::int32_t safe_reason = 0;  ///< SafeModeEntered: what Q1 answers from now on
};
using ServoEventFn = std::function<void(const ServoEvent& event)>;

/// A servo's broadcast slots (SLOTCOUNT / SLOT, docs/protocol-notes.md
/// "Broadcast slots"), as the bus reads them to lay out a broadcast answer.
struct BroadcastSlots {
  std::int32_t count = 0;  ///< SLOTCOUNT: 0 slots off
  std::int32_t slot = -1;  ///< SLOT; -1 none

  /// Slots are on for this servo: broadcast queries wait for its slot.
  bool on() const { return count > 0; }
  /// It answers broadcast queries in slot `slot` (a slot inside the count).
  bool answers() const { return on() && slot >= 0 && slot < count; }
};

/// Called for every reply the firmware wants to send: the text and the earliest
/// virtual time its first byte may start on the wire.
using ReplyFn = std::function<void(const protocol::Reply& reply, TimeUs ready_us)>;

/// Whether a frame for `frame_id` addresses a servo whose session ID is
/// `session_id`: that ID, broadcast 254, or the extra ID the duplicate_id fault
/// gave it (`alias`).
inline bool frame_addresses(std::uint8_t frame_id, std::uint8_t session_id, std::optional<std::uint8_t> alias) {
  return frame_id == session_id || frame_id == protocol::kBroadcastId || (alias && *alias == frame_id);
}

class Servo {
 public:
  Servo(ServoIdentity identity, ServoTiming timing, EepromStore& store);

  /// Power applied at now_us: boot silence, then the session is rebuilt from EEPROM.
  void power_on(TimeUs now_us);
  /// Power removed: session and virtual position lost, limp.
  void power_off(TimeUs now_us);
  PowerState power_state() const;

  /// True when a frame for `frame_id` addresses this servo (frame_addresses
  /// with its session ID and duplicate_id alias).
  bool addressed_by(std::uint8_t frame_id) const;
  /// A complete frame heard at now_us (the bus has already decided this servo
  /// hears the host's baud). The servo ignores it unless listening and addressed.
  void on_frame(const protocol::Frame& frame, TimeUs now_us, const ReplyFn& reply);

  /// The one timer: the end of the boot silence (power-on, RESET, DEFAULT +
  /// CONFIRM). A pending DEFAULT/UPDATE does not expire; the next command other
  /// than CONFIRM cancels it. Cheap when nothing is due.
  void tick(TimeUs now_us);
  /// Next time tick() has something to do, or kNever.
  TimeUs next_deadline_us() const;

  /// Once per physics period: sensors in, drive command out (profile, control law, protection).
  physics::DriveCommand control(const physics::JointReading& sensors, TimeUs now_us, double period_s);

  /// Its broadcast slots now; off ({0, -1}) unless it listens in serial mode.
  BroadcastSlots broadcast_slots() const;

  std::uint8_t session_id() const;     ///< the ID it answers to now
  std::uint32_t session_baud() const;  ///< the baud it listens and talks at now
  const ServoIdentity& identity() const;

  /// Fault hooks.
  void set_alias_id(std::optional<std::uint8_t> alias);
  void set_encoder_offset_ddeg(std::int32_t offset_ddeg);

  /// Installs the hook that hears boots end and safe-mode entries as they
  /// happen (the bus does, while an observer wants them); empty: none.
  void set_event_hook(ServoEventFn fn);

  /// State for the control API, as of the last frame/tick/control call (queries
  /// are answered from the same state).
  ServoSnapshot snapshot() const;
  /// The same without model and configuration (traces, metrics).
  ServoReadout readout() const;

  /// What the LSS button menu does (the emulator has no button): stores the
  /// operating mode in EEPROM, 0 = serial, 1 = RC position, 2 = RC wheel.
  /// Takes effect at the next power-on or RESET, so a servo in RC mode returns
  /// to serial after set_stored_rc_mode(0) and a power cycle. Works in any power state.
  void set_stored_rc_mode(std::int32_t rc_mode);

  /// The stored EEPROM image (factory values filled in for absent keys).
  const EepromImage& eeprom() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace lss::servo
