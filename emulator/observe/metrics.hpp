// Metrics in the Prometheus text exposition format 0.0.4 (docs/observability.md
// "Metrics"): the wire counters of each bus, its active faults, how late the
// real-time driver hands reply bytes out, and per-servo gauges labelled
// bus="bus0",id="5". Built on demand (a scrape), never on the bus's hot path.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/observe/real_time.hpp"

namespace lss::observe {

/// Content-Type of the text format.
inline constexpr std::string_view kPrometheusContentType = "text/plain; version=0.0.4; charset=utf-8";

/// Writes families of samples: `# HELP`, `# TYPE`, then the samples, label
/// values escaped as the format asks.
class PromText {
 public:
  using Labels = std::vector<std::pair<std::string_view, std::string>>;
  /// Starts a family (type: "counter", "gauge", "histogram").
  void family(std::string_view name, std::string_view type, std::string_view help);
  /// One sample line `name{labels} value`.
  void sample(std::string_view name, const Labels& labels, double value);
  const std::string& text() const { return out_; }

 private:
  std::string out_;
};

/// How the real-time driver of a bus keeps time (the daemon fills it): its
/// counters and its reply-byte lateness as the histogram /metrics exposes.
struct RealTimeFigures : RealTimeCounters {
  /// Reply bytes handed to the endpoints after their wire time: cumulative
  /// count at or below each upper bound (µs), ascending; plus count and sum.
  std::vector<std::pair<TimeUs, std::uint64_t>> late_buckets;
  std::uint64_t late_count = 0;
  double late_sum_us = 0.0;
};

/// The upper bounds (µs) of the reply lateness histogram.
std::span<const TimeUs> lateness_bucket_bounds_us();

/// One bus to report; `real_time` may be null (no driver: tests, replay).
struct MetricsSource {
  bus::Bus* bus = nullptr;
  const RealTimeFigures* real_time = nullptr;
};

/// The whole exposition for these buses.
std::string format_metrics(std::span<const MetricsSource> buses);

}  // namespace lss::observe
