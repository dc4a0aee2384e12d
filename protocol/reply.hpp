// Reply formatting: exactly `*<id><LETTERS><value>\r`. Pure: standard library only.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace lss::protocol {

/// A formatted reply frame, small and fixed-size (no allocation).
struct Reply {
  std::array<char, 48> data{};
  std::uint8_t size = 0;
  std::string_view view() const { return {data.data(), size}; }
};

/// `*<id><letters><value>\r`, e.g. *5QD1443\r.
Reply format_reply(std::uint8_t id, std::string_view letters, std::int32_t value);
/// `*<id><letters>\r`, e.g. *5QDT\r (a query with nothing to report).
Reply format_reply(std::uint8_t id, std::string_view letters);
/// `*<id><letters><text>\r`, e.g. *5QMSLSS-ST1\r, *5QFDDIS\r. Text is printable ASCII.
Reply format_reply(std::uint8_t id, std::string_view letters, std::string_view text);

}  // namespace lss::protocol
