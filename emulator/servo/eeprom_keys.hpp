// The names of a servo's EEPROM values (EepromImage keys), as a list for what a
// config file's initial `eeprom` table may set: derived from the parameter
// table (protocol/parameter_table.hpp), which is the one place they are spelled.
#pragma once

#include <array>
#include <string_view>

#include "protocol/parameter_table.hpp"

namespace lss::servo::key {

/// Every key, in the parameter table's order.
inline constexpr auto kAll = [] {
  std::array<std::string_view, protocol::kParamCount> keys{};
  for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = protocol::kParams[i].key;
  return keys;
}();

}  // namespace lss::servo::key
