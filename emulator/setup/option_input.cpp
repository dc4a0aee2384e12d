// The readers of one user-given value (see option_input.hpp).
#include "emulator/setup/option_input.hpp"

#include "protocol/printable.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace lss::daemon::detail {

[[noreturn]] void fail(std::string_view where, std::string_view value, std::string_view problem) {
  // Keys and values come from the user's file: a quoted key may hold a line break. The message stays one line.
  std::string msg = protocol::printable(where);
  msg += " = ";
  msg += protocol::printable(value);
  msg += ": ";
  msg += problem;
  throw ConfigError(msg);
}

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

std::optional<double> to_double(std::string_view s) {
  std::string t = trim(s);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string normalize_key(std::string_view k) {
  std::string s(k);
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  if (n.is_string())
    os << '"' << *n.value<std::string>() << '"';
  else if (n.is_table())
    os << "{...}";
  else if (n.is_array())
    os << "[...]";
  else
    n.visit([&](const auto& v) { os << v; });
  return os.str();
}

std::string as_string(const Input& in) {
  if (!in.from_file()) return in.text;
  if (auto s = in.node->value_exact<std::string>()) return *s;
  in.fail("expected a string");
}

std::int64_t as_int(const Input& in) {
  if (!in.from_file()) {
    if (auto v = to_int<std::int64_t>(in.text)) return *v;
  } else if (auto v = in.node->value_exact<std::int64_t>()) {
    return *v;
  }
  in.fail("expected an integer");
}

std::uint64_t as_uint64(const Input& in) {
  std::optional<std::uint64_t> v;
  if (!in.from_file()) {
    v = to_int<std::uint64_t>(in.text);
  } else if (auto i = in.node->value_exact<std::int64_t>(); i && *i >= 0) {
    v = static_cast<std::uint64_t>(*i);
  }
  if (!v) in.fail("expected a non-negative integer");
  return *v;
}

double as_number(const Input& in) {
  if (!in.from_file()) {
    if (auto v = to_double(in.text)) return *v;
    in.fail("expected a number");
  }
  if (auto v = in.node->value_exact<std::int64_t>()) return static_cast<double>(*v);
  if (auto v = in.node->value_exact<double>(); v && std::isfinite(*v)) return *v;
  in.fail("expected a finite number");
}

bool as_bool(const Input& in) {
  if (!in.from_file()) return true;  // a flag
  if (auto v = in.node->value_exact<bool>()) return *v;
  in.fail("expected true or false");
}

const toml::table& as_table(const Input& in) {
  if (const auto* t = in.node->as_table()) return *t;
  in.fail("expected a table");
}

std::int64_t in_range(const Input& in, std::int64_t v, std::int64_t lo, std::int64_t hi, std::string_view unit) {
  if (v < lo || v > hi)
    in.fail("expected " + std::to_string(lo) + " to " + std::to_string(hi) + (unit.empty() ? "" : " ") +
            std::string(unit));
  return v;
}

}  // namespace lss::daemon::detail
