// A TCP listener shared by the bus's byte endpoints (raw TCP, RFC 2217): several
// clients at once, every client sees every bus byte from its connection on (a
// shared wire; replies to queries written before it connected excepted), a bounded write
// queue per client; a client that cannot keep up is disconnected, never allowed to
// stall the bus. What a client's bytes mean is its ClientFilter's business.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"

namespace lss::io {

class HostLineGate;

/// One client's connection as its filter sees it.
class ClientLink {
 public:
  virtual ~ClientLink() = default;
  /// Queues wire bytes to the client; false when that exceeds the queue bound
  /// (the listener then drops the client once the filter returns).
  virtual bool queue(std::span<const std::uint8_t> wire) = 0;
  /// Discards the queued bytes not yet handed to the socket.
  virtual void discard_pending() = 0;
  /// False once the client has been disconnected.
  virtual bool open() const = 0;
  /// "HOST:PORT" of the client.
  virtual std::string peer() const = 0;
};

/// How one client's wire bytes map to bus bytes and back.
class ClientFilter {
 public:
  virtual ~ClientFilter() = default;
  /// Wire bytes sent to the client as soon as it connects.
  virtual std::vector<std::uint8_t> greeting() { return {}; }
  /// Appends the wire form of bus bytes to `wire`.
  virtual void encode(std::span<const std::uint8_t> bus, std::vector<std::uint8_t>& wire) {
    wire.insert(wire.end(), bus.begin(), bus.end());
  }
  /// Wire bytes the client wrote; replies (if any) go back through `link`.
  virtual void feed(std::span<const std::uint8_t> wire, ClientLink& link) = 0;
  /// True while the client has asked for output to be held.
  virtual bool suspended() const { return false; }
};

/// Makes the filter of a newly connected client.
using ClientFilterFactory = std::function<std::unique_ptr<ClientFilter>()>;

class TcpListener {
 public:
  /// Default bound of one client's queue of unsent bytes.
  static constexpr std::size_t kDefaultMaxQueueBytes = 64 * 1024;

  /// Binds and listens on `listen` (port 0 picks one). `label` prefixes log lines
  /// ("tcp"); `option` names the flag in the error ("--tcp"). Throws std::runtime_error.
  TcpListener(asio::io_context& io, const asio::ip::tcp::endpoint& listen, std::shared_ptr<spdlog::logger> log,
              std::string label, const std::string& option, ClientFilterFactory make_filter,
              std::size_t max_queue_bytes);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;

  /// Clients' sockets are read only while `gate` admits (host-line
  /// back-pressure); nullptr: always. The gate must outlive the listener. Set before start().
  void set_gate(HostLineGate* gate) { gate_ = gate; }
  /// Asked when a client connects: returns the test of "every reply to the
  /// host bytes written before now has left the wire" (Bus::host_mark,
  /// Bus::answered). Until it holds, the client gets no bus bytes: replies to
  /// queries written before it connected (by a client that left, or another)
  /// never reach it. Unset: it gets every byte from its connection on. Set before start().
  void set_mark_fn(std::function<std::function<bool()>()> fn) { mark_fn_ = std::move(fn); }
  /// Told by the owner when the bus advanced or took bytes (cheap when no client is joining).
  void recheck();
  /// Starts accepting clients.
  void start();
  /// Queues bus bytes to every client (in its filter's wire form); a client whose
  /// queue would exceed the bound is dropped.
  void send(std::span<const std::uint8_t> bytes);
  /// Stops accepting and disconnects every client (idempotent).
  void close();

  /// The address actually bound (with the chosen port).
  asio::ip::tcp::endpoint local_endpoint() const { return local_; }
  /// "HOST:PORT" of local_endpoint(), IPv6 hosts in brackets.
  std::string local_address() const;
  std::size_t client_count() const { return sessions_.size(); }

 protected:
  /// The logger and label the filters' own log lines use.
  spdlog::logger& log() const { return *log_; }
  const std::string& label() const { return label_; }

 private:
  class Session;
  void accept();
  void remove(const std::shared_ptr<Session>& s);

  asio::ip::tcp::acceptor acceptor_;
  asio::ip::tcp::endpoint local_;
  std::shared_ptr<spdlog::logger> log_;
  std::string label_;
  ClientFilterFactory make_filter_;
  std::size_t max_queue_bytes_;
  HostLineGate* gate_ = nullptr;
  std::set<std::shared_ptr<Session>> sessions_;
  std::function<std::function<bool()>()> mark_fn_;
  std::map<const Session*, std::function<bool()>> joining_;  // connected, earlier replies still due
  bool closed_ = false;
};

}  // namespace lss::io
