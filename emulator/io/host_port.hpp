// The one parser of "HOST:PORT" addresses (--tcp, --control, `ctl --url`): the
// split, the port range, and, for a listening socket, the IP-literal check.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lss::io {

/// A malformed address. what() says what is wrong, without repeating the text
/// (the caller names the option or key and the value the user wrote).
class HostPortError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// "HOST:PORT" split into its parts.
struct HostPort {
  std::string host;        ///< brackets of an IPv6 literal removed; never empty
  std::uint16_t port = 0;  ///< 0: the OS picks one (listening sockets)
};

/// Parses "127.0.0.1:0", "[::1]:8080", "localhost:9": HOST non-empty, PORT a
/// decimal 0..65535. Surrounding blanks are ignored. Throws HostPortError.
HostPort parse_host_port(std::string_view text);

/// An address to listen on.
struct ListenAddress {
  std::string host;        ///< an IP literal ("localhost" becomes 127.0.0.1)
  std::uint16_t port = 0;
  bool loopback = false;   ///< a loopback address (127.0.0.0/8, ::1)
};

/// parse_host_port, then HOST must be an IP literal or "localhost". Throws HostPortError.
ListenAddress parse_listen_address(std::string_view text);

}  // namespace lss::io
