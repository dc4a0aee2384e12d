// The RFC 2217 endpoint of a bus: a TcpListener speaking Telnet with the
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
#include <span>
#include <string>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"
#include "emulator/io/tcp_listener.hpp"

namespace lss::io {

/// Bytes an RFC 2217 client wrote, with the baud it has set.
using Rfc2217InputFn = std::function<void(std::span<const std::uint8_t> bytes, std::uint32_t host_baud)>;

class Rfc2217Endpoint : public TcpListener {
 public:
  /// Binds and listens on `listen` (port 0 picks one); a client's line starts at
  /// initial_baud (the bus baud) until it sets one. Bus bytes go out IAC escaped.
  /// Throws std::runtime_error.
  Rfc2217Endpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen, std::uint32_t initial_baud,
                  std::shared_ptr<spdlog::logger> log, Rfc2217InputFn on_input,
                  std::size_t max_queue_bytes = kDefaultMaxQueueBytes);

  /// "rfc2217://HOST:PORT", what pyserial's serial_for_url takes.
  std::string url() const { return "rfc2217://" + local_address(); }

 private:
  class TelnetFilter;

  std::uint32_t initial_baud_;
  Rfc2217InputFn on_input_;
};

}  // namespace lss::io
