// What a bus announces to its observers (BusObserver in bus.hpp): frames heard,
// replies sent, collisions, garbage runs, power, boots, safe-mode entries and
// the life of faults, each at the virtual time it happened. The structs are
// views valid only during the call; observers copy what they keep. The bus
// builds them only when an observer is registered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "emulator/bus/faults.hpp"
#include "emulator/time.hpp"

namespace lss::protocol {
struct Frame;
}  // namespace lss::protocol

namespace lss::bus {

/// A frame decoded from the host's bytes.
struct FrameEvent {
  const protocol::Frame& frame;
  std::uint32_t baud = 0;  ///< the host's baud it was heard at
  TimeUs at_us = 0;        ///< when its last byte arrived
  std::string_view raw;    ///< the bytes the host wrote for it, as written (sloppy input kept)
};

/// A fault that acted on one reply.
struct AppliedFault {
  std::string_view id;  ///< "f3"
  FaultKind kind = FaultKind::DropReply;
};

/// A reply a servo sent (or meant to send, when a fault dropped it).
struct ReplyEvent {
  std::size_t slot = 0;          ///< the servo's place on the bus (not its broadcast slot)
  std::uint8_t id = 0;           ///< the servo's session ID
  std::string_view cmd;          ///< the reply's letters ("QD"); empty when unknown
  std::string_view text;         ///< as the servo meant it, "*5QD1443\r"
  std::string_view wire;         ///< as it goes on the wire after faults (empty when dropped)
  TimeUs start_us = 0;           ///< its first byte starts on the wire (after delays); kNever when dropped
  TimeUs query_end_us = 0;       ///< the last byte of the query it answers
  std::span<const AppliedFault> faults;  ///< the faults that changed it, in the order they acted
  bool dropped = false;          ///< a drop_reply fault removed it
  int broadcast_slot = -1;       ///< the broadcast slot (SLOT) it answered a broadcast query in; -1: none
};

/// Two transmissions overlapped on the servo→host line.
struct CollisionEvent {
  std::size_t slot_a = 0;  ///< SIZE_MAX: a noise byte
  std::size_t slot_b = 0;
  int id_a = -1;           ///< session IDs of the servos (-1 for a noise byte)
  int id_b = -1;
  TimeUs at_us = 0;        ///< end of the first byte they shared the wire with
};

/// Consecutive host bytes the parser discarded (one run).
struct GarbageEvent {
  std::uint64_t bytes = 0;
  TimeUs at_us = 0;  ///< when the run ended (its last byte, or the byte that showed it was garbage)
};

/// Power applied to or removed from a servo.
struct PowerEvent {
  std::size_t slot = 0;
  std::uint8_t id = 0;
  bool on = false;
  TimeUs at_us = 0;
};

/// A servo finished its boot silence (power-on or RESET) and listens.
struct BootEvent {
  std::size_t slot = 0;
  std::uint8_t id = 0;  ///< the ID it answers to from now on (CID takes effect here)
  bool rc = false;      ///< it came up in RC mode (deaf to serial)
  TimeUs at_us = 0;
};

/// A servo entered safe mode (Q1 turns non-zero, status 10).
struct SafeModeEvent {
  std::size_t slot = 0;
  std::uint8_t id = 0;
  std::int32_t reason = 0;  ///< 1 current, 2 voltage, 3 temperature (as Q1)
  TimeUs at_us = 0;
};

/// How a fault's life changed.
enum class FaultChange : std::uint8_t {
  Added,
  Expired,  ///< its duration ended
  Removed,  ///< removed by the API, a scenario or clear
};

struct FaultEvent {
  const ActiveFault& fault;
  FaultChange change = FaultChange::Added;
  TimeUs at_us = 0;
};

/// A physics period ended (samplers: trace). All servos' state is that of `at_us`.
struct PhysicsEvent {
  TimeUs at_us = 0;
};

}  // namespace lss::bus
