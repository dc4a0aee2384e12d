// How the real-time driver of a bus kept time: the counters every report of it
// shows (GET /v1/bus "real_time", /metrics, the shutdown log). The driver keeps
// them (daemon::DriverStats); each report copies them whole and adds its own
// view of the reply-byte lateness histogram.
#pragma once

#include <cstdint>

#include "emulator/time.hpp"

namespace lss::observe {

struct RealTimeCounters {
  std::uint64_t wakeups = 0;
  /// Times the bus fell further behind the clock than the driver's
  /// resync_lag_us (250 ms) and gave the lag up (a warning each).
  std::uint64_t resyncs = 0;
  TimeUs lost_us = 0;     ///< virtual time given up by those re-syncs
  TimeUs max_lag_us = 0;  ///< worst lag behind the clock at a wake-up
  /// Physics periods run more than the driver's late_tick_us (1 ms) after
  /// their wall-clock due time plus the deferral (periods a re-sync gives up
  /// are in lost_us instead).
  std::uint64_t late_ticks = 0;
};

}  // namespace lss::observe
