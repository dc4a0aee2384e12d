// The names of the numbers an LSS reports, as the protocol reference gives
// them (shared/reference/lss-protocol.txt §14 LED, §23 Q and Q1): what the
// dashboard shows instead of bare numbers (GET /v1/schema). Pure data.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace lss::protocol {

/// One named value of a reported number.
struct NamedCode {
  std::int32_t code;
  std::string_view name;
};

/// Q: the status, 0-10.
inline constexpr std::array<NamedCode, 11> kStatusNames{{
    {0, "unknown"},
    {1, "limp"},
    {2, "free_moving"},
    {3, "accelerating"},
    {4, "traveling"},
    {5, "decelerating"},
    {6, "holding"},
    {7, "outside_limits"},
    {8, "stuck"},
    {9, "blocked"},
    {10, "safe_mode"},
}};

/// Q1 (in safe mode): which limit was passed, 0-3.
inline constexpr std::array<NamedCode, 4> kSafeModeReasons{{
    {0, "none"},
    {1, "current"},
    {2, "voltage"},
    {3, "temperature"},
}};

/// LED colours 0-7 and the RGB a page draws them with.
struct LedColor {
  std::int32_t code;
  std::string_view name;
  std::string_view rgb;  ///< "#rrggbb"
};
inline constexpr std::array<LedColor, 8> kLedColors{{
    {0, "off", "#000000"},
    {1, "red", "#ff0000"},
    {2, "green", "#00ff00"},
    {3, "blue", "#0000ff"},
    {4, "yellow", "#ffff00"},
    {5, "cyan", "#00ffff"},
    {6, "magenta", "#ff00ff"},
    {7, "white", "#ffffff"},
}};

}  // namespace lss::protocol
