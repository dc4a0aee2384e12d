// Fuzz target: the LSS frame parser. Arbitrary bytes, fed whole and again in
// chunks the input chooses: the same frames come out (chunking never matters),
// at most one frame per byte, every frame has a command row and at most
// kMaxModifiers modifiers, and the counters add up.
#include <cstdint>
#include <vector>

#include "fuzz/fuzz_check.hpp"
#include "protocol/parser.hpp"

namespace {

using lss::protocol::Frame;

bool same(const Frame& a, const Frame& b) {
  if (a.id != b.id || a.spec != b.spec || a.value != b.value || a.modifier_count != b.modifier_count) return false;
  for (std::uint8_t i = 0; i < a.modifier_count; ++i)
    if (a.modifiers[i].mod != b.modifiers[i].mod || a.modifiers[i].value != b.modifiers[i].value) return false;
  return true;
}

std::vector<Frame> parse(const std::uint8_t* data, std::size_t size, std::uint8_t chunk_seed) {
  lss::protocol::Parser p;
  std::vector<Frame> frames;
  std::size_t i = 0;
  std::uint32_t rng = chunk_seed | 1u;
  while (i < size) {
    rng = rng * 1103515245u + 12345u;
    std::size_t n = chunk_seed == 0 ? size : 1 + (rng >> 16) % 17;
    if (n > size - i) n = size - i;
    const std::size_t before = frames.size();
    p.feed(std::span<const std::uint8_t>(data + i, n), [&](const Frame& f) { frames.push_back(f); });
    LSS_FUZZ_CHECK(frames.size() - before <= n);  // at most one frame per byte
    i += n;
  }
  for (const auto& f : frames) {
    LSS_FUZZ_CHECK(f.spec != nullptr);
    LSS_FUZZ_CHECK(f.modifier_count <= lss::protocol::kMaxModifiers);
  }
  LSS_FUZZ_CHECK(p.stats().frames == frames.size());
  LSS_FUZZ_CHECK(p.stats().garbage_bytes <= size);
  // After a reset and a line end the parser is idle: a valid query parses.
  p.reset();
  int after = 0;
  for (char c : std::string_view("#1QD\r")) after += p.push(static_cast<std::uint8_t>(c)).has_value() ? 1 : 0;
  LSS_FUZZ_CHECK(after == 1);
  return frames;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto whole = parse(data + 1, size - 1, 0);
  const auto chunked = parse(data + 1, size - 1, data[0] == 0 ? 1 : data[0]);
  LSS_FUZZ_CHECK(whole.size() == chunked.size());
  for (std::size_t i = 0; i < whole.size(); ++i) LSS_FUZZ_CHECK(same(whole[i], chunked[i]));
  return 0;
}
