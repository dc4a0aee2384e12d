// The RFC 2217 endpoint of a bus: a TCP listener speaking Telnet with the
// COM-PORT-OPTION, so `serial_for_url("rfc2217://HOST:PORT")` opens the bus like a
// serial port. Each client has its own line settings; the bytes it writes are heard
// at the baud it set (as a pty's termios baud), and every client sees every reply
// (a shared wire). Bounded write queue per client; a client that stops reading is
// disconnected, never allowed to stall the bus.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <span>
#include <string>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"

namespace lss::io {

/// Bytes an RFC 2217 client wrote, with the baud it has set.
using Rfc2217InputFn = std::function<void(std::span<const std::uint8_t> bytes, std::uint32_t host_baud)>;

class Rfc2217Endpoint {
 public:
  /// Default bound of one client's queue of unsent bytes.
  static constexpr std::size_t kDefaultMaxQueueBytes = 64 * 1024;

  /// Binds and listens on `listen` (port 0 picks one); a client's line starts at
  /// initial_baud (the bus baud) until it sets one. Throws std::runtime_error.
  Rfc2217Endpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen, std::uint32_t initial_baud,
                  std::shared_ptr<spdlog::logger> log, Rfc2217InputFn on_input,
                  std::size_t max_queue_bytes = kDefaultMaxQueueBytes);
  ~Rfc2217Endpoint();
  Rfc2217Endpoint(const Rfc2217Endpoint&) = delete;
  Rfc2217Endpoint& operator=(const Rfc2217Endpoint&) = delete;

  /// Starts accepting clients.
  void start();
  /// Queues bus bytes to every client (IAC escaped); a client over the bound is dropped.
  void send(std::span<const std::uint8_t> bytes);
  /// Stops accepting and disconnects every client (idempotent).
  void close();

  /// The address actually bound (with the chosen port).
  asio::ip::tcp::endpoint local_endpoint() const { return local_; }
  /// "HOST:PORT" of local_endpoint(), IPv6 hosts in brackets.
  std::string local_address() const;
  /// "rfc2217://HOST:PORT", what pyserial's serial_for_url takes.
  std::string url() const { return "rfc2217://" + local_address(); }
  std::size_t client_count() const { return sessions_.size(); }

 private:
  class Session;
  void accept();
  void remove(const std::shared_ptr<Session>& s);

  asio::ip::tcp::acceptor acceptor_;
  asio::ip::tcp::endpoint local_;
  std::uint32_t initial_baud_;
  std::shared_ptr<spdlog::logger> log_;
  Rfc2217InputFn on_input_;
  std::size_t max_queue_bytes_;
  std::set<std::shared_ptr<Session>> sessions_;
  bool closed_ = false;
};

}  // namespace lss::io
