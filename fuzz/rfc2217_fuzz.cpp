// Fuzz target: the Telnet side of an RFC 2217 connection (TelnetSession), the
// one parser that takes bytes from the network. The first byte picks the
// bus's baud, whether the server greeted first, and the chunking; the rest is
// what the client sent. Fed as the endpoint feeds it (until every byte is
// taken, one Output per call), whole and again in chunks. Checked: every call
// makes progress and stops early only at a baud change; chunking never
// changes the payload, the baud each payload byte is heard at, the replies or
// the final settings; the replies are well-formed Telnet (option verbs and
// COM-PORT-OPTION subnegotiations, IAC doubled); the settings stay in their
// RFC 2217 ranges; IAC doubling round-trips.
#include <cstdint>
#include <span>
#include <vector>

#include "emulator/io/rfc2217_telnet.hpp"
#include "fuzz/fuzz_check.hpp"

namespace {

using namespace lss::io::rfc2217;

constexpr std::uint32_t kBauds[] = {9600, 115200, 500000, 921600};

struct Run {
  std::vector<std::uint8_t> data;
  std::vector<std::uint32_t> data_baud;  ///< the baud each payload byte is heard at
  std::vector<std::uint8_t> reply;
  LineSettings settings;
  bool com_port = false, suspended = false;
  std::size_t purges = 0;
};

// Feeds `in` in chunks (chunk_seed 0: whole) the way Rfc2217Endpoint does.
Run feed(std::span<const std::uint8_t> in, std::uint32_t baud, bool greet, std::uint8_t chunk_seed) {
  TelnetSession t(baud);
  Run r;
  if (greet) r.reply = t.greeting();
  std::uint32_t rng = chunk_seed | 1u;
  std::size_t i = 0;
  while (i < in.size()) {
    rng = rng * 1103515245u + 12345u;
    std::size_t n = chunk_seed == 0 ? in.size() - i : 1 + (rng >> 16) % 9;
    if (n > in.size() - i) n = in.size() - i;
    std::span<const std::uint8_t> chunk = in.subspan(i, n);
    while (!chunk.empty()) {
      const std::uint32_t heard_at = t.settings().baud;
      Output out;
      const std::size_t taken = t.feed(chunk, out);
      LSS_FUZZ_CHECK(taken >= 1 && taken <= chunk.size());      // progress: the endpoint loops on it
      LSS_FUZZ_CHECK(taken == chunk.size() || out.baud_changed);  // early only at a baud change
      LSS_FUZZ_CHECK(out.data.size() <= taken);
      if (out.baud_changed) LSS_FUZZ_CHECK(t.settings().baud != heard_at);
      r.data.insert(r.data.end(), out.data.begin(), out.data.end());
      r.data_baud.insert(r.data_baud.end(), out.data.size(), heard_at);
      r.reply.insert(r.reply.end(), out.reply.begin(), out.reply.end());
      r.purges += out.purge_to_client ? 1 : 0;
      chunk = chunk.subspan(taken);
    }
    i += n;
  }
  r.settings = t.settings();
  r.com_port = t.com_port();
  r.suspended = t.suspended();
  return r;
}

// Server replies: IAC WILL/WONT/DO/DONT <option>, or IAC SB COM-PORT <100..112> <value, IAC doubled> IAC SE.
void check_reply(const std::vector<std::uint8_t>& r) {
  std::size_t i = 0;
  while (i < r.size()) {
    LSS_FUZZ_CHECK(r[i] == kIac && i + 2 < r.size());
    const std::uint8_t verb = r[i + 1];
    if (verb == kWill || verb == kWont || verb == kDo || verb == kDont) {
      i += 3;
      continue;
    }
    LSS_FUZZ_CHECK(verb == kSb && i + 3 < r.size());
    LSS_FUZZ_CHECK(r[i + 2] == kOptComPort);
    LSS_FUZZ_CHECK(r[i + 3] >= kServerOffset && r[i + 3] <= kServerOffset + 12);
    i += 4;
    for (;;) {
      LSS_FUZZ_CHECK(i < r.size());
      if (r[i] != kIac) {
        ++i;
        continue;
      }
      LSS_FUZZ_CHECK(i + 1 < r.size());
      if (r[i + 1] == kSe) {
        i += 2;
        break;
      }
      LSS_FUZZ_CHECK(r[i + 1] == kIac);
      i += 2;
    }
  }
}

void check_settings(const LineSettings& s) {
  LSS_FUZZ_CHECK(s.baud != 0);
  LSS_FUZZ_CHECK(s.data_bits >= 5 && s.data_bits <= 8);
  LSS_FUZZ_CHECK(s.parity >= 1 && s.parity <= 5);
  LSS_FUZZ_CHECK(s.stop_bits >= 1 && s.stop_bits <= 3);
  LSS_FUZZ_CHECK((s.flow >= 1 && s.flow <= 3) || (s.flow >= 17 && s.flow <= 19));
  LSS_FUZZ_CHECK(s.inbound_flow >= 14 && s.inbound_flow <= 16);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t how = data[0];
  const std::uint32_t baud = kBauds[how & 3];
  const bool greet = (how & 4) != 0;
  const std::span<const std::uint8_t> in(data + 1, size - 1);

  const Run whole = feed(in, baud, greet, 0);
  const Run chunked = feed(in, baud, greet, static_cast<std::uint8_t>(how >> 3 | 1));
  LSS_FUZZ_CHECK(whole.data == chunked.data);
  LSS_FUZZ_CHECK(whole.data_baud == chunked.data_baud);
  LSS_FUZZ_CHECK(whole.reply == chunked.reply);
  LSS_FUZZ_CHECK(whole.settings == chunked.settings);
  LSS_FUZZ_CHECK(whole.com_port == chunked.com_port && whole.suspended == chunked.suspended);
  LSS_FUZZ_CHECK((whole.purges == 0) == (chunked.purges == 0));  // reported by the call that read it
  check_reply(whole.reply);
  check_settings(whole.settings);

  // IAC doubling round-trips: the payload, escaped, is read back as itself with nothing to answer.
  std::vector<std::uint8_t> escaped;
  TelnetSession::escape(whole.data, escaped);
  const Run back = feed(escaped, baud, false, 0);
  LSS_FUZZ_CHECK(back.data == whole.data);
  LSS_FUZZ_CHECK(back.reply.empty());
  return 0;
}
