// The control API's HTTP/1.1 server: Boost.Beast on the daemon's io_context
// (one thread, the bus's). It only moves bytes between sockets and Api::handle;
// requests are bounded in size and time, connections in number.
#pragma once

#include <utility>  // before Asio: Boost 1.74 Asio in C++20 needs std::exchange declared

#include <cstdint>
#include <functional>
#include <string_view>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "emulator/control/api.hpp"
#include "emulator/control/assets.hpp"

namespace lss::control {

struct ServerOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;                 ///< 0: the OS picks one (see ControlServer::endpoint)
  bool allow_remote = false;              ///< permit a non-loopback listen address
  std::size_t max_body_bytes = 64 * 1024; ///< larger requests get 413
  std::size_t max_connections = 64;       ///< further connections are closed at once
  std::uint32_t request_timeout_ms = 30000;  ///< idle/slow clients are dropped after this
  std::string token;                      ///< non-empty: every request needs `Authorization: Bearer <token>` (else 401)
  /// The static part of the URL space (GET / and /ui/..., see assets.hpp): served
  /// without the token (no data), 404 when it returns nullopt. Unset: no static files.
  std::function<std::optional<StaticFile>(std::string_view path)> static_files;
};

class Session;

/// A route served outside Api::handle (plain text, streams). Once the request
/// is read and authorised the server hands the connection over: the handler
/// owns the socket from then on and writes the whole response itself.
using RouteHandler =
    std::function<void(boost::asio::ip::tcp::socket socket, std::string_view target, unsigned http_version)>;

/// The HTTP server of one daemon (serves every bus of its Api).
class ControlServer {
 public:
  /// Binds and listens at once (throws std::runtime_error / std::invalid_argument
  /// with a one-line message: bad address, non-loopback without allow_remote,
  /// port in use). Serving starts with start().
  ControlServer(boost::asio::io_context& io, Api& api, ServerOptions options);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  /// Serves `method` `path` (the query string is the handler's) with `handler`; call before start().
  void add_route(std::string method, std::string path, RouteHandler handler);
  /// Starts accepting connections on the io_context.
  void start();
  /// Stops accepting and closes every open connection.
  void stop();

  /// The bound endpoint (the real port when 0 was asked).
  boost::asio::ip::tcp::endpoint endpoint() const;
  /// "http://127.0.0.1:PORT" for the READY line ("http://[::1]:PORT" for IPv6).
  std::string url() const;

 private:
  friend class Session;
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace lss::control
