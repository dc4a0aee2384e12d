// Real-time driver: steady clock → virtual time, one timerfd per bus armed at
// next_wake_us(), bounded catch-up, re-sync when far behind.
#include "emulator/daemon/driver.hpp"

#include <sys/timerfd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "emulator/physics/threaded_plant.hpp"

namespace lss::daemon {

BusDriver::BusDriver(io::asio::io_context& io, bus::Bus& bus, Clock::time_point start,
                     std::shared_ptr<spdlog::logger> log, DriverLimits limits)
    : io_(io), bus_(bus), start_(start), log_(std::move(log)), limits_(limits), timer_(io),
      threaded_(dynamic_cast<physics::ThreadedPlant*>(&bus.plant())) {
  // steady_clock is CLOCK_MONOTONIC (libstdc++ on Linux), so its time points are the timerfd's.
  static_assert(std::chrono::steady_clock::is_steady);
  const int fd = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) throw std::runtime_error(std::string("timerfd_create: ") + std::strerror(errno));
  timer_.assign(fd);
  bus_.set_output_sink([this](std::span<const std::uint8_t> bytes, TimeUs at_us) {
    out_.insert(out_.end(), bytes.begin(), bytes.end());
    out_due_.emplace_back(at_us, bytes.size());
  });
}

void BusDriver::add_output(OutputFn fn) { outputs_.push_back(std::move(fn)); }

void BusDriver::start(Clock::time_point start) {
  start_ = start;
  stopped_ = false;
  run_due();
}

void BusDriver::stop() {
  stopped_ = true;
  set_timer(kNever);
  flush();
}

void BusDriver::await_timer() {
  waiting_ = true;
  timer_.async_wait(io::asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
    if (ec) return;  // the driver is gone (its descriptor closed): touch nothing
    waiting_ = false;
    if (stopped_ || armed_for_ == kNever) return;
    // Seen in the same batch as a host byte that set the timer later: not due
    // yet, and that set cleared the expiry, so waiting again cannot spin.
    if (clock_now_us() < armed_for_) {
      await_timer();
      return;
    }
    armed_for_ = kNever;  // expired: readable until set again, so no wait until then (set_timer)
    run_due();
  });
}

void BusDriver::set_timer(TimeUs at) {
  itimerspec spec{};  // zero: disarmed
  if (at != kNever) {
    const auto since_epoch = start_.time_since_epoch() + std::chrono::microseconds(at + offset_us_);
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(since_epoch).count();
    spec.it_value.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
    spec.it_value.tv_nsec = static_cast<long>(ns % 1'000'000'000);
    if (spec.it_value.tv_sec == 0 && spec.it_value.tv_nsec == 0) spec.it_value.tv_nsec = 1;  // 0 would disarm
  }
  armed_for_ = at;
  ::timerfd_settime(timer_.native_handle(), TFD_TIMER_ABSTIME, &spec, nullptr);  // also clears its expirations: not readable
  if (at != kNever && !waiting_) await_timer();
}

TimeUs BusDriver::clock_now_us() const {
  auto since = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - start_).count();
  return static_cast<TimeUs>(since) - offset_us_;
}

void BusDriver::flush() {
  if (out_.empty()) {
    out_due_.clear();
    return;
  }
  const TimeUs now = clock_now_us();
  for (const auto& [due, n] : out_due_) stats_.reply_byte_late.add(now - due, n);
  out_due_.clear();
  for (const auto& fn : outputs_) fn(std::span<const std::uint8_t>(out_.data(), out_.size()));
  out_.clear();
}

TimeUs BusDriver::resync_if_far_behind() {
  TimeUs target = clock_now_us();
  TimeUs lag = target - bus_.now_us();
  stats_.max_lag_us = std::max(stats_.max_lag_us, lag);
  if (lag > limits_.resync_lag_us) {
    offset_us_ += lag;
    stats_.lost_us += lag;
    ++stats_.resyncs;
    log_->warn("bus {}: physics {:.0f} ms behind real time; re-synced (virtual time now runs {:.0f} ms behind the "
               "wall clock)",
               bus_.config().name, static_cast<double>(lag) / 1000.0, static_cast<double>(offset_us_) / 1000.0);
    return bus_.now_us();
  }
  // Behind by more than the driver means to be (a quiet bus's batching is not "behind").
  if (lag - deferral_us() > limits_.late_warn_us && target - last_late_log_us_ > 5'000'000) {
    log_->warn("bus {}: physics behind real time by {:.1f} ms, catching up", bus_.config().name,
               static_cast<double>(lag) / 1000.0);
    last_late_log_us_ = target;
  }
  return target;
}

TimeUs BusDriver::deferral_us() const {
  if (bus_.config().timing != bus::Timing::Real) return 0;
  return batching() ? std::max(limits_.defer_us, limits_.quiet_defer_us) : limits_.defer_us;
}

bool BusDriver::batching() const {
  return quiet_ && limits_.quiet_defer_us > 0 && bus_.config().timing == bus::Timing::Real && bus_.wire_idle();
}

void BusDriver::advance(TimeUs to, TimeUs clock) {
  // Periods due before this run late: more than late_tick_us after the time
  // the driver meant to run them (their due time plus the deferral).
  const TimeUs late_before = clock - limits_.late_tick_us - deferral_us();
  if (bus_.now_us() < late_before) {
    const std::uint64_t ticks = bus_.counters().physics_ticks;
    bus_.advance_to(std::min(to, late_before - 1));
    stats_.late_ticks += bus_.counters().physics_ticks - ticks;
  }
  bus_.advance_to(to);
}

TimeUs BusDriver::sync() {
  TimeUs now = resync_if_far_behind();
  if (now > bus_.now_us()) advance(now, now);
  flush();
  return std::max(now, bus_.now_us());
}

void BusDriver::host_input(std::span<const std::uint8_t> bytes, std::uint32_t host_baud) {
  if (stopped_) return;
  TimeUs now = sync();  // the periods a quiet bus left for later run first (counted late only past quiet_defer_us)
  last_host_us_ = now;
  quiet_ = false;
  if (threaded_ && threaded_->is_inline()) {  // a host is talking: steps back on the worker
    threaded_->set_inline(false);
    ++stats_.steps_moved_to_worker;
  }
  bus_.host_write(bytes, now, host_baud);
  bus_.advance_to(now);
  finish_wire_burst();
  flush();
  arm();
}

void BusDriver::finish_wire_burst() {
  if (bus_.config().timing != bus::Timing::Fast) return;
  const TimeUs horizon = clock_now_us() + limits_.fast_lookahead_us;
  while (!bus_.wire_idle()) {
    const TimeUs next = bus_.next_event_us();
    if (next > horizon) break;
    bus_.advance_to(next);
  }
}

void BusDriver::reschedule() {
  if (stopped_) return;
  flush();
  arm();
}

void BusDriver::run_due() {
  if (stopped_) return;
  ++stats_.wakeups;
  const TimeUs target = resync_if_far_behind();

  const auto wall0 = Clock::now();
  while (bus_.now_us() < target) {
    advance(std::min(target, bus_.now_us() + limits_.slice_us), clock_now_us());
    flush();
    if (Clock::now() - wall0 > std::chrono::microseconds(limits_.wall_budget_us)) {
      // Let endpoints in; come back at once for the rest.
      catching_up_ = true;
      io::asio::post(io_, [this] {
        catching_up_ = false;
        run_due();
      });
      return;
    }
  }
  finish_wire_burst();
  flush();
  note_quiet();
  if (after_advance_) after_advance_(bus_.now_us());
  arm();
}

void BusDriver::note_quiet() {
  if (quiet_ || !bus_.wire_idle()) return;
  if (bus_.now_us() - last_host_us_ < limits_.inline_physics_after_quiet_us) return;
  quiet_ = true;
  if (threaded_ && !threaded_->is_inline()) {
    threaded_->set_inline(true);
    ++stats_.steps_moved_inline;
  }
}

TimeUs BusDriver::next_wake_us() const {
  const TimeUs next = bus_.next_event_us();
  if (next == kNever || bus_.config().timing != bus::Timing::Real) return next;
  const TimeUs output = bus_.next_output_us();
  if (output == kNever && batching()) return next + limits_.quiet_defer_us;
  // Wait for the bytes finishing within the hold after the first, if any: a
  // byte alone (115200: the next is 87 µs away) is not held at all.
  const TimeUs held = output == kNever ? kNever : bus_.output_run_end_us(output, limits_.output_hold_us);
  return std::max(next, std::min(next + deferral_us(), held));
}

void BusDriver::arm() {
  if (stopped_ || catching_up_) return;
  const TimeUs next = next_wake_us();
  if (next == armed_for_) return;  // already waiting for exactly that (or for nothing)
  set_timer(next);
}

}  // namespace lss::daemon
