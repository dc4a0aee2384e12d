// Incremental LSS frame parser: bytes in, frames out, any chunking.
// Bounded memory, never throws on input, never allocates per byte.
// Pure: standard library only.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "protocol/command_index.hpp"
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
  /// '\n', a '#' starting the next command, or, in a group line
  /// (`#0QD0QC0\r`), the letter that shows the next letters cannot be a
  /// modifier of the current command (the 'Q' of QC; the 'O' of `D5CO9`).
  /// At most one frame per byte. The rules are in docs/protocol-notes.md.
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
  enum class State : std::uint8_t { Idle, Id, Letters, Value, ModLetters, ModValue, Discard };
  /// A number being read: sign, magnitude (saturating), or a TRUE/FALSE word.
  struct Number {
    std::uint32_t magnitude = 0;
    bool negative = false;
    bool have_sign = false;
    bool have_digits = false;
    bool overflow = false;  ///< beyond 32 bits signed
    bool word = false;      ///< came from TRUE/FALSE
  };

  void start_frame();
  void start_group_command();
  void discard();
  void count_discarded();
  std::optional<Frame> finish();
  // push() by state: the ID digits, the command letters, a (modifier) value, modifier letters.
  std::optional<Frame> on_id(char c);
  std::optional<Frame> on_letters(char c);
  std::optional<Frame> on_value(char c);
  std::optional<Frame> on_mod_letters(char c);
  std::optional<Frame> complete_command();
  bool resolve_run_as_command();
  bool append_letter(char c);
  bool run_can_be_modifier() const;
  const ModifierSpec* run_exact_modifier() const;
  void store_modifier();
  static bool accumulate(Number& n, char c);

  State state_ = State::Idle;
  std::uint8_t len_ = 0;                 // bytes of the current command so far (bounded)
  char run_[kMaxLetters] = {};           // current run of letters, upper case
  std::uint8_t run_len_ = 0;
  std::uint64_t run_key_ = 0;            // run_ packed as a lookup key
  std::uint16_t id_ = 0;                 // saturates above 255
  bool have_id_ = false;
  const CommandSpec* spec_ = nullptr;    // the current command's row, once resolved
  Number value_{};
  const ModifierSpec* mod_ = nullptr;    // the modifier whose value is being read
  Number mod_value_{};
  std::array<Modifier, kMaxModifiers> mods_{};
  std::uint8_t mod_count_ = 0;
  bool mod_invalid_ = false;             // a modifier was malformed or out of range
  ParserStats stats_{};
};

}  // namespace lss::protocol
