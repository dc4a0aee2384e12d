// Back-pressure of one bus's host line (shared/DESIGN.md "The host line"): the
// endpoints that feed the bus (the pty master, every TCP and RFC 2217 client)
// read only while the bytes in flight on its host→servo line are under a bound.
// Past it they park: the kernel holds what the host writes and the host's
// write() blocks, as on a UART, and nothing is dropped. Once the line has
// drained to half the bound, the parked endpoints resume in the order they
// parked, each with one read granted before it asks again: with reads as large
// as the bound (4 KiB) that read fills the line again, so several TCP clients
// flooding at once are read in turns, one read each. Pure bookkeeping: no I/O,
// no clock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace lss::io {

class HostLineGate {
 public:
  /// Bytes in flight on the host line at which endpoints stop reading: 4 KiB,
  /// 44 ms of line at 921600 (0.43 s at 9600). Small beside the kernel's own
  /// buffers (a pty holds ~64 KiB), so a host's write() blocks within a few
  /// percent of when a UART would make it block.
  static constexpr std::size_t kDefaultHoldBytes = 4096;

  /// Holds at `hold_bytes` in flight; resumes at hold_bytes / 2 or fewer.
  explicit HostLineGate(std::size_t hold_bytes = kDefaultHoldBytes);
  HostLineGate(const HostLineGate&) = delete;
  HostLineGate& operator=(const HostLineGate&) = delete;

  /// Asked by an endpoint before each read. True: read now. False: the line is
  /// full; `resume` is called once, from update(), when it has drained: it
  /// grants one read without asking (the endpoint asks again after it).
  /// `resume` must not read into the bus synchronously; it arms (or posts)
  /// the endpoint's read.
  bool admit(std::function<void()> resume);
  /// The bytes in flight now (after host bytes were written or the bus advanced).
  void update(std::size_t in_flight);

  /// The line is past the bound: endpoints are parked, not reading.
  bool held() const { return held_; }
  /// Endpoints parked now.
  std::size_t parked() const { return parked_.size(); }
  /// Times the line filled up and the endpoints were held (GET /v1/bus would show it).
  std::uint64_t holds() const { return holds_; }
  std::size_t hold_bytes() const { return hold_bytes_; }

 private:
  std::size_t hold_bytes_;
  std::size_t resume_bytes_;
  bool held_ = false;
  std::uint64_t holds_ = 0;
  std::vector<std::function<void()>> parked_;
};

}  // namespace lss::io
