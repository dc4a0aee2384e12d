// The raw TCP endpoint of a bus: a TcpListener whose clients' bytes are the bus
// bytes as they are (an identity filter). Every client sees every reply (a shared
// wire); a client that cannot keep up is disconnected, never allowed to stall the bus.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"
#include "emulator/io/tcp_listener.hpp"

namespace lss::io {

/// Bytes a TCP client wrote.
using TcpInputFn = std::function<void(std::span<const std::uint8_t> bytes)>;

class TcpEndpoint : public TcpListener {
 public:
  /// Binds and listens on `listen` (port 0 picks one). Throws std::runtime_error.
  TcpEndpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen, std::shared_ptr<spdlog::logger> log,
              TcpInputFn on_input, std::size_t max_queue_bytes = kDefaultMaxQueueBytes);
};

}  // namespace lss::io
