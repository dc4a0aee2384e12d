// The query string of a request target ("/v1/events?state_hz=10&sniff=1"):
// the one parser every route uses (no percent-decoding: the API's values are
// plain numbers and names).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace lss::control {

/// The part after '?' (without any '#...'), or empty.
inline std::string_view query_of(std::string_view target) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view rest = target.substr(q + 1);
  return rest.substr(0, rest.find('#'));
}

/// The value of `key` in `target`'s query string, or nullopt when absent.
inline std::optional<std::string> query_param(std::string_view target, std::string_view key) {
  std::string_view rest = query_of(target);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const auto eq = pair.find('=');
    if (pair.substr(0, eq) == key) return std::string(eq == std::string_view::npos ? "" : pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    rest.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

/// The value of `key`, or empty when absent.
inline std::string query_value(std::string_view target, std::string_view key) {
  return query_param(target, key).value_or("");
}

}  // namespace lss::control
