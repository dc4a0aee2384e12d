// The raw TCP endpoint of a bus: a listening socket, several clients at once,
// every client sees every reply (a shared wire). Each client has a bounded write
// queue; a client that cannot keep up is disconnected, never allowed to stall the bus.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <span>
#include <string>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"

namespace lss::io {

/// Bytes a TCP client wrote.
using TcpInputFn = std::function<void(std::span<const std::uint8_t> bytes)>;

class TcpEndpoint {
 public:
  /// Default bound of one client's queue of unsent bytes.
  static constexpr std::size_t kDefaultMaxQueueBytes = 64 * 1024;

  /// Binds and listens on `listen` (port 0 picks one). Throws std::runtime_error.
  TcpEndpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen, std::shared_ptr<spdlog::logger> log,
              TcpInputFn on_input, std::size_t max_queue_bytes = kDefaultMaxQueueBytes);
  ~TcpEndpoint();
  TcpEndpoint(const TcpEndpoint&) = delete;
  TcpEndpoint& operator=(const TcpEndpoint&) = delete;

  /// Starts accepting clients.
  void start();
  /// Queues bytes to every client; a client whose queue would exceed the bound is dropped.
  void send(std::span<const std::uint8_t> bytes);
  /// Stops accepting and disconnects every client (idempotent).
  void close();

  /// The address actually bound (with the chosen port).
  asio::ip::tcp::endpoint local_endpoint() const { return local_; }
  /// "HOST:PORT" of local_endpoint(), IPv6 hosts in brackets.
  std::string local_address() const;
  std::size_t client_count() const { return sessions_.size(); }

 private:
  class Session;
  void accept();
  void remove(const std::shared_ptr<Session>& s);

  asio::io_context& io_;
  asio::ip::tcp::acceptor acceptor_;
  asio::ip::tcp::endpoint local_;
  std::shared_ptr<spdlog::logger> log_;
  TcpInputFn on_input_;
  std::size_t max_queue_bytes_;
  std::set<std::shared_ptr<Session>> sessions_;
  bool closed_ = false;
};

}  // namespace lss::io
