// The control port's observability routes (docs/observability.md):
//   GET /metrics        Prometheus text format 0.0.4, every bus
//   GET /v1/sniff       the sniffer as a live stream of JSON lines (chunked);
//                       ?bus=NAME for one bus. Several listeners at once; one
//                       that reads too slowly is dropped, never waited for.
#pragma once

#include <cstddef>
#include <memory>

#include "emulator/control/server.hpp"

namespace lss::daemon {
class App;
}  // namespace lss::daemon

namespace lss::control {

/// Limits of the live sniffer stream.
struct SniffStreamLimits {
  std::size_t max_listeners = 16;                ///< further GET /v1/sniff get 503
  std::size_t max_pending_bytes = 1u << 20;      ///< a listener this far behind is dropped
};

class ObserveRoutes {
 public:
  /// Adds the routes to `server` (before it starts).
  ObserveRoutes(daemon::App& app, ControlServer& server, SniffStreamLimits limits = {});
  ~ObserveRoutes();
  ObserveRoutes(const ObserveRoutes&) = delete;
  ObserveRoutes& operator=(const ObserveRoutes&) = delete;

  /// Closes every live stream (shutdown).
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace lss::control
