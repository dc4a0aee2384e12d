// GET /v1/events (and /v1/buses/<name>/events): the dashboard's live stream,
// Server-Sent Events on a connection the server hands over. Per client, at
// the rates it asks for: `state` (servos, faults, environment, bus), `world`
// (body poses) and `sniff` (the sniffer's records, batched). Everything runs
// on the daemon's io thread; each client has one write in flight and a
// bounded backlog: one that stops reading is dropped, never waited for, and
// never makes the daemon buffer more than max_pending_bytes for it.
#pragma once

#include "emulator/io/asio.hpp"

#include <chrono>
#include <cstddef>
#include <memory>
#include <vector>

#include "emulator/control/server.hpp"
#include "emulator/control/target.hpp"

namespace lss::observe {
class Sniffer;
}  // namespace lss::observe

namespace lss::control {

/// Limits of the event stream.
struct EventStreamLimits {
  std::size_t max_clients = 32;                    ///< further streams get 503
  std::size_t max_pending_bytes = 1u << 20;        ///< a client this far behind is dropped
  unsigned max_hz = 50;                            ///< state_hz and world_hz: 0..max_hz
  std::chrono::milliseconds sniff_batch{50};       ///< at most one sniff event per this
  std::chrono::milliseconds keepalive{15000};      ///< a comment line after this long without an event
};

/// One bus a stream can follow.
struct StreamBus {
  ControlTarget* target = nullptr;
  observe::Sniffer* sniffer = nullptr;  ///< nullptr: ?sniff=1 is refused
};

class EventStreams {
 public:
  /// `buses` in configuration order (the first is /v1/events's); they must outlive this.
  EventStreams(boost::asio::io_context& io, std::vector<StreamBus> buses, EventStreamLimits limits = {});
  ~EventStreams();
  EventStreams(const EventStreams&) = delete;
  EventStreams& operator=(const EventStreams&) = delete;

  /// Adds GET /v1/events and GET /v1/buses/<name>/events to `server` (before it starts).
  void add_routes(ControlServer& server);
  /// Closes every stream (shutdown).
  void stop();
  /// Streams open now.
  std::size_t client_count() const;
  /// Streams dropped because their backlog passed max_pending_bytes, since start.
  std::size_t dropped_slow() const;

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace lss::control
