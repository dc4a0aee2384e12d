// Virtual time of the emulator core: integer microseconds, passed in, never read from a clock.
#pragma once

#include <cstdint>
#include <limits>

namespace lss {

/// A point in virtual time, microseconds since the bus was created.
using TimeUs = std::int64_t;
/// No event pending.
inline constexpr TimeUs kNever = std::numeric_limits<TimeUs>::max();

}  // namespace lss
