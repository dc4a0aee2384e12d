// Untrusted bytes (bus traffic, user keys and values) as one printable line.
// Pure: standard library only.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace lss::protocol {

/// Printable ASCII as is; '\r' and '\n' as the two-character escapes \r and \n;
/// every other byte (control bytes, '\\', bytes >= 0x7f) as \xNN. The result
/// never contains a line break, so it fits a log line or a one-line error.
/// Longer than `max_len` characters of output: cut there and "..." appended.
std::string printable(std::string_view text, std::size_t max_len = std::string::npos);

}  // namespace lss::protocol
