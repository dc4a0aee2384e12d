// Whole HTTP/1.1 responses written straight to a socket, for the routes the
// server hands whole connections to (metrics, streams, their refusals).
#pragma once

#include "emulator/io/asio.hpp"

#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>

namespace lss::control {

/// Writes a whole response and closes the connection.
inline void answer_and_close(boost::asio::ip::tcp::socket socket, std::string response) {
  using tcp = boost::asio::ip::tcp;
  auto sock = std::make_shared<tcp::socket>(std::move(socket));
  auto text = std::make_shared<std::string>(std::move(response));
  boost::asio::async_write(*sock, boost::asio::buffer(*text), [sock, text](const boost::system::error_code&, std::size_t) {
    boost::system::error_code ignored;
    sock->shutdown(tcp::socket::shutdown_both, ignored);
    sock->close(ignored);
  });
}

/// A complete response with `Connection: close`.
inline std::string http_response(unsigned status, std::string_view reason, std::string_view content_type,
                                 const std::string& body) {
  return "HTTP/1.1 " + std::to_string(status) + " " + std::string(reason) + "\r\nServer: lss-emu\r\nContent-Type: " +
         std::string(content_type) + "\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n\r\n" + body;
}

}  // namespace lss::control
