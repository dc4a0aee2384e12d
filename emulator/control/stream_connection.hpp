// One long-lived HTTP response streamed to a client (GET /v1/events,
// GET /v1/sniff): text is queued and written one async_write at a time, the
// client is dropped when the text the daemon holds for it passes a bound (it
// reads too slowly: never waited for), and a read that ends means it left.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>

namespace lss::control {

class StreamConnection : public std::enable_shared_from_this<StreamConnection> {
 public:
  /// Called once, when the connection ends for any reason but close(): "it went
  /// away", "its backlog passed the limit (it read too slowly)".
  using DropFn = std::function<void(const char* why)>;

  /// `max_backlog_bytes`: the most the daemon holds for this client, queued and
  /// being written together.
  StreamConnection(boost::asio::ip::tcp::socket socket, std::size_t max_backlog_bytes, DropFn on_drop);
  StreamConnection(const StreamConnection&) = delete;
  StreamConnection& operator=(const StreamConnection&) = delete;

  /// Starts watching for the client leaving (it sends nothing after its request).
  void start();
  /// Queues text and writes it when the write in flight is done. Returns false
  /// (and drops the client) when that would put the backlog over the bound, or
  /// when the connection is closed already.
  bool send(std::string_view text);
  /// Bytes held for the client: queued, and being written.
  std::size_t backlog() const { return pending_.size() + writing_.size(); }
  std::size_t max_backlog() const { return max_backlog_; }
  /// Drops the client with `why` (on_drop runs unless closed already).
  void drop(const char* why);
  /// Shuts the socket and frees the backlog; on_drop does not run.
  void close();
  bool closed() const { return closed_; }

 private:
  void kick();
  void watch();

  boost::asio::ip::tcp::socket socket_;
  const std::size_t max_backlog_;
  DropFn on_drop_;
  std::string pending_, writing_;
  bool in_flight_ = false;
  bool closed_ = false;
  char read_buf_[256];
};

/// The reason StreamConnection::send gives a client it drops for its backlog.
inline constexpr const char* kReadTooSlowly = "its backlog passed the limit (it read too slowly)";

}  // namespace lss::control
