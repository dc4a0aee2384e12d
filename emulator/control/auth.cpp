// Bearer-token check of the control API (see auth.hpp).
#include "emulator/control/auth.hpp"

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lss::control {

namespace {

// Compares without an early exit: the time does not tell how much of a guess matched.
bool equal_constant_time(std::string_view a, std::string_view b) {
  std::uint8_t diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = a.size() > b.size() ? a.size() : b.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = static_cast<std::uint8_t>(i < a.size() ? a[i] : 0);
    const auto y = static_cast<std::uint8_t>(i < b.size() ? b[i] : 0);
    diff |= static_cast<std::uint8_t>(x ^ y);
  }
  return diff == 0;
}

}  // namespace

std::string read_token_file(const std::string& path, std::string_view option) {
  const std::string what = std::string(option) + " = " + path;  // the shape of every option message
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(what + ": cannot read it");
  std::ostringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ' || token.back() == '\t'))
    token.pop_back();
  if (token.empty()) throw std::runtime_error(what + ": the file is empty");
  for (char c : token)
    if (static_cast<unsigned char>(c) <= ' ' || c == 0x7f)
      throw std::runtime_error(what +
                               ": the token holds whitespace or control bytes (one line of printable text expected)");
  return token;
}

bool bearer_authorized(std::string_view authorization, std::string_view token) {
  constexpr std::string_view kScheme = "Bearer ";
  if (authorization.size() < kScheme.size()) return false;
  // The scheme is case-insensitive (RFC 7235); it is not secret.
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    char c = authorization[i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    char k = kScheme[i];
    if (k >= 'A' && k <= 'Z') k = static_cast<char>(k - 'A' + 'a');
    if (c != k) return false;
  }
  return equal_constant_time(authorization.substr(kScheme.size()), token);
}

}  // namespace lss::control
