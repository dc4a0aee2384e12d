// Real-time driver: steady clock → virtual time, one timer per bus armed at
// next_wake_us(), bounded catch-up, re-sync when far behind.
#include "emulator/daemon/driver.hpp"

#include <algorithm>

#include "emulator/physics/threaded_plant.hpp"

namespace lss::daemon {

BusDriver::BusDriver(io::asio::io_context& io, bus::Bus& bus, Clock::time_point start,
                     std::shared_ptr<spdlog::logger> log, DriverLimits limits)
    : io_(io), bus_(bus), start_(start), log_(std::move(log)), limits_(limits), timer_(io),
      threaded_(dynamic_cast<physics::ThreadedPlant*>(&bus.plant())) {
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
  timer_.cancel();
  flush();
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
  TimeUs next = next_wake_us();
  if (next == kNever) {
    timer_.cancel();
    armed_for_ = kNever;
    return;
  }
  if (next == armed_for_) return;  // already waiting for exactly that
  armed_for_ = next;
  timer_.expires_at(start_ + std::chrono::microseconds(next + offset_us_));
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec) return;  // cancelled (re-armed or stopped)
    armed_for_ = kNever;
    run_due();
  });
}

}  // namespace lss::daemon
