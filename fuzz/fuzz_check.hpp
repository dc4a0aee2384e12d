// What every fuzz target shares: a check that is never compiled out (a broken
// invariant aborts, so libFuzzer records the input), and a reader that turns
// the fuzz input into choices.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string_view>

namespace lss::fuzz {

/// Aborts with the failed invariant's text: a finding, not a crash of the harness.
#define LSS_FUZZ_CHECK(cond)                                                         \
  do {                                                                               \
    if (!(cond)) {                                                                   \
      std::fprintf(stderr, "invariant broken: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                  \
    }                                                                                \
  } while (0)

/// Consumes the fuzz input front to back; past the end every read is 0.
class Input {
 public:
  explicit Input(std::span<const std::uint8_t> data) : data_(data) {}
  bool empty() const { return pos_ >= data_.size(); }
  std::uint8_t byte() { return pos_ < data_.size() ? data_[pos_++] : 0; }
  std::uint32_t u16() { return static_cast<std::uint32_t>(byte()) | static_cast<std::uint32_t>(byte()) << 8; }
  std::uint32_t u32() { return u16() | u16() << 16; }
  /// Up to max_len bytes (the length is the next byte).
  std::span<const std::uint8_t> bytes(std::size_t max_len) {
    std::size_t n = byte() % (max_len + 1);
    if (n > data_.size() - pos_) n = data_.size() - pos_;
    auto s = data_.subspan(pos_, n);
    pos_ += n;
    return s;
  }

 private:
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
};

}  // namespace lss::fuzz
