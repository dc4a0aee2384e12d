// The real-time driver of one bus: maps the steady clock onto the bus's virtual
// time and wakes up when the bus next has something to do (a byte finishing on
// the wire, a physics period, a servo timer); under real timing a little later
// where nobody can tell, so that one wake-up serves several events (the
// output hold and the deferral of DriverLimits; on a quiet bus, several
// physics periods a wake-up). Late wake-ups catch
// up in bounded slices so endpoints stay served; when the bus falls far behind
// real time (an overloaded machine) the driver re-syncs: it forgets the lost
// time, logs a warning and carries on, as MuJoCo's simulate loop does.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include <spdlog/logger.h>

#include "emulator/bus/bus.hpp"
#include "emulator/daemon/lateness.hpp"
#include "emulator/io/asio.hpp"
#include "emulator/observe/real_time.hpp"
#include "emulator/time.hpp"

namespace lss::physics {
class ThreadedPlant;
}  // namespace lss::physics

namespace lss::daemon {

/// Tunables of the driver (defaults suit a 1 ms physics period).
struct DriverLimits {
  TimeUs slice_us = 5'000;          ///< virtual time advanced per bus call while catching up
  TimeUs wall_budget_us = 20'000;   ///< wall time spent catching up before yielding to I/O
  TimeUs resync_lag_us = 250'000;   ///< further behind than this: forget the lag (warning)
  TimeUs late_warn_us = 20'000;     ///< behind by more than this beyond the deferral: "physics behind" (rate-limited)
  /// Fast timing: how far the bus may run ahead of the clock to finish what is
  /// on the wire at once. A burst there lasts microseconds of virtual time
  /// (a thousandth of real timing's); finishing it in the same call hands the
  /// replies over without a timer wake-up per microsecond of it. Bounded, so
  /// motion and physics stay on the wall clock to within this.
  TimeUs fast_lookahead_us = 1'000;
  /// A physics period that runs more than this after the time the driver
  /// meant to run it (its wall-clock due time plus the deferral below) is
  /// counted late (RealTimeCounters::late_ticks): it missed its 1 ms slot.
  TimeUs late_tick_us = 1'000;
  /// A MuJoCo bus (ThreadedPlant) steps on the I/O thread once the host has
  /// been quiet this long and the wire is idle, and on its physics thread
  /// again from the next host byte on: no hand-off while nobody talks (the
  /// idle cost), no step holding a reply byte while somebody does.
  TimeUs inline_physics_after_quiet_us = 100'000;
  /// Real timing: a reply byte may be handed over up to this long after it
  /// finished on the modelled wire, so that the bytes finishing within it go
  /// out in one write and one wake-up (at 921600 a byte lasts 10.9 µs: a
  /// wake-up per byte costs more CPU than the rest of a round trip). A byte
  /// with none finishing within this after it is not held: at 115200 and
  /// below every byte leaves at its own time. 0: every byte at its own time.
  TimeUs output_hold_us = 50;
  /// Real timing: an event that sends no byte before Bus::next_output_us (a
  /// host byte arriving, a physics period) may run up to this
  /// long after its due time, together with the next byte that does leave.
  /// Below late_tick_us, so no physics period runs late because of it.
  /// (A quiet bus defers further: quiet_defer_us.)
  TimeUs defer_us = 200;
  /// Real timing, a quiet bus (the host quiet for inline_physics_after_quiet_us,
  /// nothing on the wire): its events (physics periods, servo timers) may run
  /// up to this long after their due time, so that one wake-up runs several
  /// (at a 1 ms period, 4 instead of 1). Nobody can tell while it is quiet:
  /// nothing leaves the bus, and the control API syncs the bus before it
  /// reads or changes it. The cost: the next host byte first runs the periods
  /// left over (up to this much; ~75 µs of CPU each at 251 servos) before it
  /// is heard, and the thread that sleeps longer wakes up a little slower.
  /// Measured (docs/benchmarks.md, "Third round"): 14 % less CPU for an idle
  /// 251-servo daemon; the first reply after a quiet spell came back 77 µs
  /// (921600) and 55 µs (115200) later at the median. 0: no batching.
  TimeUs quiet_defer_us = 3'000;
};

/// Counters of the driver (benchmarks, logs).
/// The driver's counters (reported whole by GET /v1/bus and /metrics) and more.
struct DriverStats : observe::RealTimeCounters {
  /// Times the physics steps moved to the I/O thread (host quiet) and back (host talking).
  std::uint64_t steps_moved_inline = 0, steps_moved_to_worker = 0;
  /// Every servo→host byte: when it was handed to the endpoints minus when it
  /// finished on the modelled wire (what the emulator adds to the wire's timing).
  LatenessHistogram reply_byte_late;
};

class BusDriver {
 public:
  using Clock = std::chrono::steady_clock;
  /// Receives what the bus released, coalesced per wake-up.
  using OutputFn = std::function<void(std::span<const std::uint8_t>)>;

  /// `start` is virtual time 0 of the bus.
  BusDriver(io::asio::io_context& io, bus::Bus& bus, Clock::time_point start, std::shared_ptr<spdlog::logger> log,
            DriverLimits limits = {});
  BusDriver(const BusDriver&) = delete;
  BusDriver& operator=(const BusDriver&) = delete;

  /// Adds an endpoint that receives every reply byte.
  void add_output(OutputFn fn);
  /// Starts the wake-up loop; `start` becomes virtual time 0 (the bus was built at 0).
  void start(Clock::time_point start);
  /// Stops waking up (shutdown).
  void stop();

  /// Virtual time of the clock now (not of the bus).
  TimeUs clock_now_us() const;
  /// Advances the bus to the clock's now and returns that time.
  TimeUs sync();
  /// Host bytes heard now at host_baud.
  void host_input(std::span<const std::uint8_t> bytes, std::uint32_t host_baud);
  /// Re-arms the wake-up after an outside change of the bus.
  void reschedule();

  /// The virtual time of the next wake-up: the bus's next event, or under
  /// real timing up to DriverLimits::defer_us later, when no byte can leave
  /// before then but output_hold_us, and quiet_defer_us later on a quiet bus
  /// with nothing to send (kNever: nothing to wait for).
  TimeUs next_wake_us() const;

  const DriverStats& stats() const { return stats_; }
  /// Called after every wake-up with the virtual time the bus reached (log hooks).
  void set_after_advance(std::function<void(TimeUs)> fn) { after_advance_ = std::move(fn); }

 private:
  void run_due();
  /// Fast timing: advances the bus while the wire is busy, up to the clock + fast_lookahead_us.
  void finish_wire_burst();
  /// The clock's now, after giving up the lag when the bus is too far behind (logged).
  TimeUs resync_if_far_behind();
  /// bus.advance_to(to) when the clock reads `clock`; counts the physics periods it runs late.
  void advance(TimeUs to, TimeUs clock);
  void flush();
  void arm();
  /// Waits on the wake-up timer; when it expires, run_due runs.
  void await_timer();
  /// Sets the wake-up timer to virtual time `at` (kNever: disarmed).
  void set_timer(TimeUs at);
  /// How long an event that sends no byte may wait (Real timing; see DriverLimits).
  TimeUs deferral_us() const;
  /// Notes a quiet bus (see DriverLimits::quiet_defer_us) and moves a
  /// ThreadedPlant's steps to the I/O thread (inline_physics_after_quiet_us).
  void note_quiet();
  /// Real timing, quiet, nothing on the wire: events may wait quiet_defer_us.
  bool batching() const;

  io::asio::io_context& io_;
  bus::Bus& bus_;
  Clock::time_point start_;
  TimeUs offset_us_ = 0;  // virtual = (steady − start) − offset: grows by the time given up on re-syncs
  std::shared_ptr<spdlog::logger> log_;
  DriverLimits limits_;
  // The wake-up: a timerfd of our own, set to absolute times and waited on
  // (never read: setting it again clears its expirations). Asio's steady_timer
  // set its own timerfd twice a wake-up (when a wait ends, to the next timer
  // or far away, and again when we armed), and each set reprograms the
  // guest's timer, a busy daemon's dearest system call (docs/benchmarks.md);
  // this sets it once, for one epoll_ctl a wait.
  io::asio::posix::stream_descriptor timer_;
  bool waiting_ = false;  // a wait on timer_ is pending (queued only after a set: never on an expired fd)
  std::vector<OutputFn> outputs_;
  std::vector<std::uint8_t> out_;
  /// Per sink call not yet flushed: when its bytes finished on the wire, and how many.
  std::vector<std::pair<TimeUs, std::size_t>> out_due_;
  std::function<void(TimeUs)> after_advance_;
  physics::ThreadedPlant* threaded_ = nullptr;  // the bus's plant when it is one (MuJoCo)
  TimeUs last_host_us_ = 0;                     // virtual time of the last host bytes
  bool quiet_ = false;                          // no host bytes for inline_physics_after_quiet_us
  TimeUs armed_for_ = kNever;
  TimeUs last_late_log_us_ = -1'000'000'000;
  bool catching_up_ = false;
  bool stopped_ = false;
  DriverStats stats_;
};

}  // namespace lss::daemon
