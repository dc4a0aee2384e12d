// The names of a servo's EEPROM values (EepromImage keys), as a list for what a
// config file's initial `eeprom` table may set: derived from the parameter
// table (protocol/parameter_table.hpp), which is the one place they are spelled.
#pragma once

#include <array>
#include <string_view>

#include "protocol/parameter_table.hpp"

namespace lss::servo::key {

/// Number of stored rows (session-only rows such as the broadcast slots have no EEPROM key).
inline constexpr std::size_t kStoredCount = [] {
  std::size_t n = 0;
  for (const auto& p : protocol::kParams) n += p.stored;
  return n;
}();

/// Every stored key, in the parameter table's order.
inline constexpr auto kAll = [] {
  std::array<std::string_view, kStoredCount> keys{};
  std::size_t n = 0;
  for (const auto& p : protocol::kParams)
    if (p.stored) keys[n++] = p.key;
  return keys;
}();

}  // namespace lss::servo::key
