// Host-line back-pressure bookkeeping (see host_gate.hpp).
#include "emulator/io/host_gate.hpp"

#include <utility>

namespace lss::io {

HostLineGate::HostLineGate(std::size_t hold_bytes)
    : hold_bytes_(hold_bytes > 0 ? hold_bytes : 1), resume_bytes_(hold_bytes_ / 2) {}

bool HostLineGate::admit(std::function<void()> resume) {
  if (!held_) return true;
  parked_.push_back(std::move(resume));
  return false;
}

void HostLineGate::update(std::size_t in_flight) {
  if (!held_) {
    if (in_flight >= hold_bytes_) {
      held_ = true;
      ++holds_;
    }
    return;
  }
  if (in_flight > resume_bytes_) return;
  held_ = false;
  // Every parked endpoint gets its turn, first parked first; one that parks
  // again from inside its resume (it must not) would join the next round.
  std::vector<std::function<void()>> turn;
  turn.swap(parked_);
  for (auto& resume : turn) resume();
}

}  // namespace lss::io
