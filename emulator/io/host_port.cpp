// HOST:PORT parsing (see host_port.hpp).
#include "emulator/io/host_port.hpp"

#include <charconv>

#include "emulator/io/asio.hpp"

namespace lss::io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

HostPort parse_host_port(std::string_view text) {
  std::string_view t = trim(text);
  std::size_t colon = t.rfind(':');
  if (colon == std::string_view::npos || colon == 0)
    throw HostPortError("expected HOST:PORT, e.g. 127.0.0.1:0 (port 0 picks one)");
  std::string_view host = t.substr(0, colon), port_text = t.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty()) throw HostPortError("expected HOST:PORT, e.g. 127.0.0.1:0 (the host is missing)");
  unsigned port = 0;
  auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || ec != std::errc{} || end != port_text.data() + port_text.size() || port > 65535)
    throw HostPortError("port must be 0 to 65535");
  return {std::string(host), static_cast<std::uint16_t>(port)};
}

ListenAddress parse_listen_address(std::string_view text) {
  HostPort hp = parse_host_port(text);
  if (hp.host == "localhost") hp.host = "127.0.0.1";
  boost::system::error_code ec;
  auto addr = asio::ip::make_address(hp.host, ec);
  if (ec) throw HostPortError("host must be an IP address or localhost");
  return {addr.to_string(), hp.port, addr.is_loopback()};
}

}  // namespace lss::io
