// Reply formatting: `*<id><LETTERS><value>\r`, fixed-size, no allocation.
#include "protocol/reply.hpp"

namespace lss::protocol {
namespace {

void put(Reply& r, char c) {
  if (r.size < r.data.size()) r.data[r.size++] = c;
}
void put(Reply& r, std::string_view s) {
  for (char c : s) put(r, c);
}
void put_unsigned(Reply& r, std::uint32_t v) {
  char digits[10];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v != 0);
  while (n > 0) put(r, digits[--n]);
}
void put_head(Reply& r, std::uint8_t id, std::string_view letters) {
  put(r, '*');
  put_unsigned(r, id);
  put(r, letters);
}
// Keeps room for the final '\r' whatever the text length.
void put_tail(Reply& r) {
  if (r.size >= r.data.size()) r.size = static_cast<std::uint8_t>(r.data.size() - 1);
  put(r, '\r');
}

}  // namespace

Reply format_reply(std::uint8_t id, std::string_view letters, std::int32_t value) {
  Reply r;
  put_head(r, id, letters);
  if (value < 0) {
    put(r, '-');
    put_unsigned(r, static_cast<std::uint32_t>(-(static_cast<std::int64_t>(value))));
  } else {
    put_unsigned(r, static_cast<std::uint32_t>(value));
  }
  put_tail(r);
  return r;
}

Reply format_reply(std::uint8_t id, std::string_view letters) {
  Reply r;
  put_head(r, id, letters);
  put_tail(r);
  return r;
}

Reply format_reply(std::uint8_t id, std::string_view letters, std::string_view text) {
  Reply r;
  put_head(r, id, letters);
  for (char c : text)
    if (c >= 0x20 && c < 0x7f) put(r, c);  // never a control byte inside a reply
  put_tail(r);
  return r;
}

}  // namespace lss::protocol
