// Test helpers: parse a string into frames and describe frames as text.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "protocol/parser.hpp"

namespace lss::protocol::test {

/// Feeds every byte of `text` to a fresh parser (or `p`) and returns the frames.
inline std::vector<Frame> parse_all(std::string_view text, Parser* p = nullptr) {
  Parser local;
  Parser& parser = p != nullptr ? *p : local;
  std::vector<Frame> out;
  for (char c : text)
    if (auto f = parser.push(static_cast<std::uint8_t>(c))) out.push_back(*f);
  return out;
}

/// "5 D 1423 CH=400 T=10": id, letters of the row, value if any, modifiers in order.
inline std::string describe(const Frame& f) {
  std::string s = std::to_string(f.id) + " " + std::string(f.spec->letters);
  if (f.value) s += " " + std::to_string(*f.value);
  for (std::uint8_t i = 0; i < f.modifier_count; ++i) {
    const auto& m = f.modifiers[i];
    s += " " + std::string(modifier_spec(m.mod).letters) + "=" + std::to_string(m.value);
  }
  return s;
}

inline std::string describe(const std::vector<Frame>& frames) {
  std::string s;
  for (const Frame& f : frames) {
    if (!s.empty()) s += " | ";
    s += describe(f);
  }
  return s;
}

}  // namespace lss::protocol::test
