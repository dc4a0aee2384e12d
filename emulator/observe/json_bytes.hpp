// The one writer of wire bytes into JSON, for the record's lines and the
// sniffer's: a pure-ASCII string literal (quotes included), printable ASCII as
// is, \r \n \t \" \\ escaped, every other byte as \u00XX (the bytes on this
// wire are not text: a byte >= 0x80 is one code point U+0080..U+00FF, so
// record_format's bytes_from_json_string gives the bytes back).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace lss::observe {

inline void append_bytes_json(std::string& out, std::string_view bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += '"';
  for (const char ch : bytes) {
    const auto b = static_cast<std::uint8_t>(ch);
    switch (b) {
      case '\r': out += "\\r"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      default:
        if (b >= 0x20 && b < 0x7F) {
          out += ch;
        } else {  // control bytes and bytes ≥ 0x7F (not text on this wire): the line stays ASCII
          out += "\\u00";
          out += kHex[b >> 4];
          out += kHex[b & 15];
        }
    }
  }
  out += '"';
}

}  // namespace lss::observe
