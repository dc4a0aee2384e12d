// A decoded LSS command frame: what the parser yields and a servo consumes.
// Pure: standard library only.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "protocol/command.hpp"

namespace lss::protocol {

/// Broadcast: every servo acts (and every servo answers a query).
inline constexpr std::uint8_t kBroadcastId = 254;
/// The "button menu" ID: a servo in that mode answers to 255 (see docs/protocol-notes.md).
inline constexpr std::uint8_t kMode255Id = 255;
/// At most this many modifiers follow one action (T, S, SD, CH, CL).
inline constexpr std::size_t kMaxModifiers = 5;

struct Modifier {
  Mod mod;
  std::int32_t value;
};

/// One command for one ID. A group line (`#0QD0QC0\r`) yields one Frame per command.
struct Frame {
  std::uint8_t id = 0;                   ///< 0..255 as written on the wire
  const CommandSpec* spec = nullptr;     ///< never null in a yielded frame
  std::optional<std::int32_t> value;     ///< after the range rule of the row
  std::array<Modifier, kMaxModifiers> modifiers{};
  std::uint8_t modifier_count = 0;

  Cmd cmd() const { return spec->cmd; }
  /// The value of modifier m, if present.
  std::optional<std::int32_t> modifier(Mod m) const {
    for (std::uint8_t i = 0; i < modifier_count; ++i)
      if (modifiers[i].mod == m) return modifiers[i].value;
    return std::nullopt;
  }
};

}  // namespace lss::protocol
