// ThreadedPlant: runs the wrapped plant's step() on a worker thread while the
// caller goes on with the wire, in lockstep with it.
//
// Why: one MuJoCo step of a large bus (251 servos: ~150 µs of CPU) would
// otherwise hold the daemon's only I/O thread, and a reply byte due during it
// would leave late. The firmware only sees the plant through Plant's calls,
// and the bus makes them all at physics periods (command() and reading()
// before step()), so nothing needs the step's result until the next period.
//
// The rule that keeps this exactly equivalent to calling the plant directly:
// step() waits for the step in flight (if any), starts the next one and
// returns; every other call that reads or changes the plant first waits for
// the step in flight. So every call sees the plant in the same state, in the
// same order, as without the thread: outputs are identical, bit for bit (a
// unit test checks it). joint_count() and period_us() are fixed at
// construction and never wait.
//
// Inline mode (set_inline): step() runs the inner step on the caller's thread
// instead, after the step in flight. Same calls in the same order, so the same
// results; it saves the hand-off to the worker and back (two wake-ups a period),
// which is most of an idle bus's cost beyond the step itself. The daemon steps
// inline while no host is talking and on the worker while one is.
//
// One thread (the bus's) calls this object; the worker only ever runs the
// inner step(). An exception thrown by the inner step (a MuJoCo fatal error)
// is rethrown by the next call that waits for it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "emulator/physics/plant.hpp"

namespace lss::physics {

class ThreadedPlant final : public Plant {
 public:
  /// Takes the plant and starts its worker thread.
  explicit ThreadedPlant(std::unique_ptr<Plant> inner);
  /// Waits for the step in flight, then stops the worker.
  ~ThreadedPlant() override;
  ThreadedPlant(const ThreadedPlant&) = delete;
  ThreadedPlant& operator=(const ThreadedPlant&) = delete;

  std::size_t joint_count() const override { return joint_count_; }
  TimeUs period_us() const override { return period_us_; }

  void command(std::size_t joint, const DriveCommand& cmd) override;
  /// Waits for the previous step, starts this one on the worker, returns at once.
  void step() override;
  /// Waits for the step in flight. The reference is valid until the next step().
  const JointReading& reading(std::size_t joint) const override;

  void set_powered(std::size_t joint, bool powered) override;
  void set_supply_mv(std::int32_t supply_mv) override;
  void set_ambient_dc(std::int32_t ambient_dc) override;
  void set_external_torque_mnm(std::size_t joint, double torque_mnm) override;
  void set_blocked(std::size_t joint, bool blocked) override;
  void set_extra_heat_w(std::size_t joint, double watts) override;
  /// The wrapped plant's (fixed at construction: no wait).
  const WorldGeometry* world() const override { return inner_->world(); }
  /// Waits for the step in flight, like reading().
  void body_poses(BodyPoses& out) const override;

  /// The wrapped plant, once no step is in flight (valid until the next step()).
  Plant& inner();
  /// inner(): the bus's control loop then calls the wrapped plant directly.
  Plant& settled() override { return inner(); }
  /// Blocks until no step is in flight; rethrows what that step threw.
  void wait_idle() const;
  /// Steps started so far (on the worker or inline).
  std::uint64_t steps_started() const { return steps_started_; }
  /// true: step() runs the inner step on the caller's thread; false (the default): on the worker.
  void set_inline(bool on) { inline_ = on; }
  bool is_inline() const { return inline_; }

 private:
  void run();

  std::unique_ptr<Plant> inner_;
  const std::size_t joint_count_;
  const TimeUs period_us_;

  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::atomic<bool> busy_{false};  ///< a step is requested or running; cleared (release) when it ends
  bool start_ = false;             ///< under mutex_: the worker should take a step
  bool stop_ = false;              ///< under mutex_: the worker should exit
  mutable std::exception_ptr error_;  ///< what the last step threw; written before busy_ clears
  std::uint64_t steps_started_ = 0;
  bool inline_ = false;  ///< only the caller's thread reads or writes it
  std::thread worker_;
};

}  // namespace lss::physics
