// ThreadedPlant: the wrapped plant's step() on a worker thread, every other
// call waiting for it (see threaded_plant.hpp for why this is exact).
#include "emulator/physics/threaded_plant.hpp"

#include <pthread.h>

#include <stdexcept>
#include <utility>

namespace lss::physics {

namespace {
std::unique_ptr<Plant> require(std::unique_ptr<Plant> p) {
  if (!p) throw std::invalid_argument("ThreadedPlant: no plant to wrap");
  return p;
}
}  // namespace

ThreadedPlant::ThreadedPlant(std::unique_ptr<Plant> inner)
    : inner_(require(std::move(inner))),
      joint_count_(inner_->joint_count()),
      period_us_(inner_->period_us()),
      worker_([this] { run(); }) {
  // Named for top -H, perf and gdb (at most 15 characters); a failure only loses the name.
  pthread_setname_np(worker_.native_handle(), "lss-physics");
}

ThreadedPlant::~ThreadedPlant() {
  {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return !busy_.load(std::memory_order_acquire); });
    stop_ = true;
  }
  cv_.notify_all();
  worker_.join();
}

void ThreadedPlant::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return start_ || stop_; });
    if (!start_) return;  // stop_ with no step pending
    start_ = false;
    lock.unlock();
    std::exception_ptr error;
    try {
      inner_->step();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    error_ = std::move(error);
    busy_.store(false, std::memory_order_release);
    cv_.notify_all();
  }
}

void ThreadedPlant::wait_idle() const {
  // Fast path: the step ended long ago (the usual case: a step takes a fraction of the period).
  if (busy_.load(std::memory_order_acquire)) {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return !busy_.load(std::memory_order_acquire); });
  }
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void ThreadedPlant::step() {
  wait_idle();
  if (inline_) {
    ++steps_started_;
    inner_->step();
    return;
  }
  {
    std::lock_guard lock(mutex_);
    busy_.store(true, std::memory_order_relaxed);
    start_ = true;
    ++steps_started_;
  }
  cv_.notify_all();
}

void ThreadedPlant::command(std::size_t joint, const DriveCommand& cmd) {
  wait_idle();
  inner_->command(joint, cmd);
}

void ThreadedPlant::body_poses(BodyPoses& out) const {
  wait_idle();
  inner_->body_poses(out);
}

const JointReading& ThreadedPlant::reading(std::size_t joint) const {
  wait_idle();
  return inner_->reading(joint);
}

void ThreadedPlant::set_powered(std::size_t joint, bool powered) {
  wait_idle();
  inner_->set_powered(joint, powered);
}

void ThreadedPlant::set_supply_mv(std::int32_t supply_mv) {
  wait_idle();
  inner_->set_supply_mv(supply_mv);
}

void ThreadedPlant::set_ambient_dc(std::int32_t ambient_dc) {
  wait_idle();
  inner_->set_ambient_dc(ambient_dc);
}

void ThreadedPlant::set_external_torque_mnm(std::size_t joint, double torque_mnm) {
  wait_idle();
  inner_->set_external_torque_mnm(joint, torque_mnm);
}

void ThreadedPlant::set_blocked(std::size_t joint, bool blocked) {
  wait_idle();
  inner_->set_blocked(joint, blocked);
}

void ThreadedPlant::set_extra_heat_w(std::size_t joint, double watts) {
  wait_idle();
  inner_->set_extra_heat_w(joint, watts);
}

Plant& ThreadedPlant::inner() {
  wait_idle();
  return *inner_;
}

}  // namespace lss::physics
