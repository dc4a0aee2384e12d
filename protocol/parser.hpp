// Incremental LSS frame parser: bytes in, frames out, any chunking.
// Bounded memory, never throws on input, never allocates per byte.
// Pure: standard library only.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "protocol/frame.hpp"

namespace lss::protocol {

/// Counters of what the parser saw.
struct ParserStats {
  std::uint64_t frames = 0;         ///< frames yielded
  std::uint64_t garbage_bytes = 0;  ///< bytes discarded (outside a frame, or of a discarded frame)
  std::uint64_t discarded_frames = 0;  ///< started frames thrown away (unknown command, bad value, overlong)
};

class Parser {
 public:
  /// Longest frame text kept between '#' and its end; longer frames are discarded.
  static constexpr std::size_t kMaxFrameLength = 64;

  /// Feeds one byte. Returns a frame when this byte completes one: a '\r' or
  /// '\n', a '#' starting the next command, or the first letter of the next
  /// command of a group line (`#0QD0QC0\r`). At most one frame per byte.
  std::optional<Frame> push(std::uint8_t byte);

  /// Feeds a buffer, calling on_frame(const Frame&) for each frame in order.
  template <class F>
  void feed(std::span<const std::uint8_t> bytes, F&& on_frame) {
    for (std::uint8_t b : bytes)
      if (auto f = push(b)) on_frame(*f);
  }

  /// Forgets any partial frame (e.g. after a line break condition / baud change).
  void reset();

  const ParserStats& stats() const { return stats_; }

 private:
  // Implementation state lives in parser.cpp's design; fixed-size members only.
  enum class State : std::uint8_t { Idle, Id, Letters, Value, ModLetters, ModValue, Discard };
  State state_ = State::Idle;
  std::uint8_t len_ = 0;                 // bytes of the current frame so far
  char letters_[8] = {};                 // pending letters, upper case
  std::uint8_t letter_count_ = 0;
  std::int64_t number_ = 0;
  bool negative_ = false;
  bool have_digits_ = false;
  bool overflow_ = false;
  std::uint16_t id_ = 0;
  bool have_id_ = false;
  Frame frame_{};
  ParserStats stats_{};
};

}  // namespace lss::protocol
