// One value the user gave, on the command line or in the config file, and the
// typed readers the option table (options.cpp) checks it with. An Input knows
// where it was written ("--baud", or "c.toml: bus[0].baud") and the text as the
// user typed it, so every reader's error is one ConfigError line
// "<where> = <value>: <problem>". Internal to the options library.
#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include <toml++/toml.h>

#include "emulator/setup/options.hpp"

namespace lss::daemon::detail {

/// Throws the ConfigError "<where> = <value>: <problem>".
[[noreturn]] void fail(std::string_view where, std::string_view value, std::string_view problem);
/// Without leading and trailing blanks.
std::string trim(std::string_view s);
/// A TOML value as a user would write it ("\"x\"", 3, {...}).
std::string node_text(const toml::node& n);
/// '-' in a key read as '_' (boot-delay = boot_delay).
std::string normalize_key(std::string_view k);
/// A finite number, or nothing.
std::optional<double> to_double(std::string_view s);

/// A whole integer of type Int (blanks around allowed), or nothing.
template <class Int>
std::optional<Int> to_int(std::string_view s) {
  std::string t = trim(s);
  Int v{};
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc{} || p != t.data() + t.size()) return std::nullopt;
  return v;
}

/// Items (strings or numbers) joined by `sep`.
template <class List>
std::string join(const List& items, std::string_view sep = ", ") {
  std::string s;
  for (const auto& i : items) {
    if (!s.empty()) s += sep;
    if constexpr (std::is_arithmetic_v<std::decay_t<decltype(i)>>)
      s += std::to_string(i);
    else
      s += std::string(i);
  }
  return s;
}

/// One value the user gave.
struct Input {
  std::string where{};               ///< "--baud", or "c.toml: bus[0].baud"
  std::string text{};                ///< command line: the text after the option
  const toml::node* node = nullptr;  ///< file: the value
  std::string file{};                ///< file: its name
  std::string path{};                ///< file: the key path ("bus[0].load.mass_kg")

  bool from_file() const { return node != nullptr; }
  /// The value as the user wrote it.
  std::string shown() const { return node ? node_text(*node) : text; }
  /// Throws the ConfigError naming this value.
  [[noreturn]] void fail(std::string_view problem) const { detail::fail(where, shown(), problem); }
  Origin origin() const { return {where, shown()}; }
  /// A value inside this one (a key of a table, an element of an array).
  Input child(std::string_view key, const toml::node& n) const { return at(file, path + "." + std::string(key), n); }
  Input element(std::size_t i, const toml::node& n) const { return at(file, path + "[" + std::to_string(i) + "]", n); }

  /// The value at `path` of file `file`.
  static Input at(std::string_view file, std::string path, const toml::node& n) {
    return Input{std::string(file) + ": " + path, "", &n, std::string(file), std::move(path)};
  }
  /// The text given to a command-line option.
  static Input cli(std::string_view option, std::string_view text) { return Input{std::string(option), std::string(text)}; }
};

/// Readers: the value as that type, else the ConfigError naming it.
std::string as_string(const Input& in);
std::int64_t as_int(const Input& in);
std::uint64_t as_uint64(const Input& in);  ///< non-negative; up to 2^64-1 on the command line
double as_number(const Input& in);         ///< finite
bool as_bool(const Input& in);             ///< a command-line flag is true
const toml::table& as_table(const Input& in);  ///< file values only
/// v when lo <= v <= hi, else the ConfigError "expected lo to hi unit".
std::int64_t in_range(const Input& in, std::int64_t v, std::int64_t lo, std::int64_t hi, std::string_view unit = "");

/// One of `choices`, else "expected a or b" / "expected one of a, b, c".
template <std::size_t N>
std::string as_choice(const Input& in, const std::array<std::string_view, N>& choices) {
  std::string v = as_string(in);
  if (std::find(choices.begin(), choices.end(), v) == choices.end())
    in.fail(N == 2 ? "expected " + join(choices, " or ") : "expected one of " + join(choices));
  return v;
}

}  // namespace lss::daemon::detail
