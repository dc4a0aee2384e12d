// The bus baud rates LSS servos support: the protocol page's list plus the two
// of firmware 370. The one list every layer (servo CB, wire, options) uses.
// Pure: standard library only.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace lss::protocol {

inline constexpr std::array<std::uint32_t, 11> kSupportedBauds = {9600,   19200,  38400,  57600,  115200, 230400,
                                                                  250000, 460800, 500000, 750000, 921600};

/// True for a rate of kSupportedBauds.
constexpr bool is_supported_baud(std::int64_t baud) {
  return std::find(kSupportedBauds.begin(), kSupportedBauds.end(), baud) != kSupportedBauds.end();
}

}  // namespace lss::protocol
