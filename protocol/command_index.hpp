// Fast lookup helpers over the command table for the parser: command letters
// packed into an integer key (5 bits per letter) and a binary search over the
// sorted keys, so a lookup costs a handful of integer compares.
// Pure: standard library only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "protocol/command.hpp"

namespace lss::protocol {

/// Longest run of command letters the parser keeps ("CEMFALSE" is 8).
inline constexpr std::size_t kMaxLetters = 10;

/// Appends one upper-case letter A–Z to a key.
constexpr std::uint64_t key_append(std::uint64_t key, char upper) {
  return (key << 5) | static_cast<std::uint64_t>(upper - 'A' + 1);
}

/// The key of upper-case letters; 0 when empty, too long or not A–Z.
std::uint64_t letters_key(std::string_view upper);

/// Row with exactly this key, or nullptr.
const CommandSpec* find_command_key(std::uint64_t key);

}  // namespace lss::protocol
