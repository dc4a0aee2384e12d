// The pty endpoint of a bus: a pseudo-terminal in raw mode whose slave side is
// reachable through a stable symlink (e.g. /tmp/ttyLSS0), so host software opens
// it like a USB serial adapter. It only moves bytes: input to a callback, output
// written without ever blocking (what the pty cannot take is dropped).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"

namespace lss::io {

class HostLineGate;

/// Bytes a host wrote, with the baud its tty is set to at that moment.
using PtyInputFn = std::function<void(std::span<const std::uint8_t> bytes, std::uint32_t host_baud)>;

class PtyEndpoint {
 public:
  /// Creates the pty (raw mode, baud set to initial_baud) and the symlink at
  /// link_path (parent directories created; a stale link is replaced; any other
  /// existing file is an error). Throws std::runtime_error with a clear message.
  PtyEndpoint(asio::io_context& io, std::string link_path, std::uint32_t initial_baud,
              std::shared_ptr<spdlog::logger> log, PtyInputFn on_input);
  /// Closes the pty and removes the symlink.
  ~PtyEndpoint();
  PtyEndpoint(const PtyEndpoint&) = delete;
  PtyEndpoint& operator=(const PtyEndpoint&) = delete;

  /// Reads only while `gate` admits (host-line back-pressure); nullptr: always.
  /// The gate must outlive the endpoint. Set before start().
  void set_gate(HostLineGate* gate) { gate_ = gate; }
  /// Starts reading host bytes (and watching clients come and go).
  void start();
  /// Writes to the host without blocking. Bytes are dropped when no client has
  /// the pty open (as a closed serial port loses them; a later client never
  /// reads stale replies) or when the pty buffer is full.
  void send(std::span<const std::uint8_t> bytes);
  /// Stops reading, closes the pty and removes the symlink (idempotent).
  void close();

  const std::string& link_path() const { return link_path_; }
  /// The /dev/pts/N path the link points to.
  const std::string& slave_path() const { return slave_path_; }
  /// Baud currently set on the tty by the host (or initial_baud).
  std::uint32_t host_baud() const;
  /// Clients holding the slave open now (inotify), or -1 when that cannot be known.
  int clients_open() const { return clients_known_ ? clients_open_ : -1; }
  /// Bytes dropped: nobody had the pty open, or its buffer was full.
  std::uint64_t dropped_bytes() const { return dropped_bytes_; }

 private:
  void read_some();
  /// Reads what the tty holds while the gate admits (the first read without
  /// asking when the gate granted it); then waits for more (read_some) or
  /// parks until the gate resumes it.
  void read_now(bool granted = false);
  void watch_clients();
  void drain_client_events();
  void handle_client_events(const char* buf, std::size_t n);

  std::string link_path_;
  std::string slave_path_;
  std::uint32_t initial_baud_;
  std::shared_ptr<spdlog::logger> log_;
  PtyInputFn on_input_;
  HostLineGate* gate_ = nullptr;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);  // a parked resume outliving us does nothing
  int master_fd_ = -1;
  int slave_fd_ = -1;  // our own, so a client's close never turns into EIO on the master
  asio::posix::stream_descriptor master_;
  asio::posix::stream_descriptor inotify_;
  int clients_open_ = 0;
  bool clients_known_ = false;  // inotify watch in place and no event lost
  bool dropping_ = false;
  bool closed_ = false;
  std::uint64_t dropped_bytes_ = 0;
  std::array<std::uint8_t, 4096> read_buf_{};
  alignas(8) std::array<char, 1024> inotify_buf_{};  // inotify_event records
};

}  // namespace lss::io
