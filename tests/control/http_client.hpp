// A raw HTTP/1.1 client for the control plane's tests: sends a request and
// returns everything the server sent until it closed (status line, headers,
// body), or until `until` appears in it when that is given.
#pragma once

#include "emulator/io/asio.hpp"

#include <string>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

namespace lss::control::testing {

/// The response to `request_text` (sent as is) from `ep`.
inline std::string raw_exchange(const boost::asio::ip::tcp::endpoint& ep, const std::string& request_text,
                                const std::string& until = {}) {
  boost::asio::io_context cio;
  boost::asio::ip::tcp::socket s(cio);
  s.connect(ep);
  boost::asio::write(s, boost::asio::buffer(request_text));
  std::string out;
  boost::system::error_code ec;
  char buf[65536];
  for (;;) {
    std::size_t n = s.read_some(boost::asio::buffer(buf), ec);
    out.append(buf, n);
    if (ec || (!until.empty() && out.find(until) != std::string::npos)) break;
  }
  return out;
}

/// GET `path` with `Connection: close` (and a bearer token when given).
inline std::string raw_get(const boost::asio::ip::tcp::endpoint& ep, const std::string& path,
                           const std::string& token = {}) {
  std::string req = "GET " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
  if (!token.empty()) req += "Authorization: Bearer " + token + "\r\n";
  return raw_exchange(ep, req + "\r\n");
}

/// The body of a whole response (after the blank line).
inline std::string body_of(const std::string& response) {
  const auto at = response.find("\r\n\r\n");
  return at == std::string::npos ? std::string() : response.substr(at + 4);
}

}  // namespace lss::control::testing
