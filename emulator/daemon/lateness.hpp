// LatenessHistogram: how late things happened against the time they were due,
// in microseconds, at fixed cost and memory (the driver records every reply
// byte it writes). Exact to 1 µs up to 1 ms, to 1 ms up to 1 s; beyond that
// one bucket (the maximum is kept exactly). Percentiles are the upper edge of
// their bucket, so they never understate.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

#include "emulator/time.hpp"

namespace lss::daemon {

class LatenessHistogram {
 public:
  /// `count` events `late_us` late (negative: early, counted as 0).
  void add(TimeUs late_us, std::uint64_t count = 1) {
    if (count == 0) return;
    const TimeUs l = std::max<TimeUs>(late_us, 0);
    buckets_[bucket_of(l)] += count;
    count_ += count;
    sum_us_ += static_cast<double>(l) * static_cast<double>(count);
    max_us_ = std::max(max_us_, l);
  }

  std::uint64_t count() const { return count_; }
  TimeUs max_us() const { return max_us_; }
  /// Sum of every event's lateness (negative ones counted as 0).
  double sum_us() const { return sum_us_; }

  /// Events less than `bound_us` late; exact when the bound is a bucket edge
  /// (any value up to 1 ms, whole milliseconds up to 1 s), else rounded down to one.
  std::uint64_t count_below_us(TimeUs bound_us) const {
    if (bound_us <= 0) return 0;
    const std::size_t end = bound_us >= kCoarseLimit ? kBuckets - 1 : bucket_of(bound_us);
    std::uint64_t n = 0;
    for (std::size_t b = 0; b < end; ++b) n += buckets_[b];
    return n;
  }

  /// The q-quantile (0 ≤ q ≤ 1): the smallest bucket edge at or below which
  /// at least q of the events lie; 0 when empty.
  TimeUs percentile_us(double q) const {
    if (count_ == 0) return 0;
    q = std::clamp(q, 0.0, 1.0);
    const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;  // 1-based
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      seen += buckets_[b];
      if (seen >= rank) return b == kBuckets - 1 ? max_us_ : std::min(upper_edge(b), max_us_);
    }
    return max_us_;
  }

 private:
  static constexpr TimeUs kFineLimit = 1'000;        // 1 µs buckets below this
  static constexpr TimeUs kCoarseLimit = 1'000'000;  // 1 ms buckets below this
  static constexpr std::size_t kFine = kFineLimit;
  static constexpr std::size_t kCoarse = (kCoarseLimit - kFineLimit) / 1'000;
  static constexpr std::size_t kBuckets = kFine + kCoarse + 1;

  static std::size_t bucket_of(TimeUs l) {
    if (l < kFineLimit) return static_cast<std::size_t>(l);
    if (l < kCoarseLimit) return kFine + static_cast<std::size_t>((l - kFineLimit) / 1'000);
    return kBuckets - 1;
  }
  static TimeUs upper_edge(std::size_t b) {
    if (b < kFine) return static_cast<TimeUs>(b);
    return kFineLimit + static_cast<TimeUs>(b - kFine + 1) * 1'000 - 1;
  }

  std::array<std::uint64_t, kBuckets> buckets_{};
  std::uint64_t count_ = 0;
  double sum_us_ = 0.0;
  TimeUs max_us_ = 0;
};

}  // namespace lss::daemon
