// The RFC 2217 Telnet state machine alone: bytes in, payload and replies out.
// The client side is written as pyserial's rfc2217 client sends it.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "emulator/io/rfc2217_telnet.hpp"

namespace lss::io::rfc2217 {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes sub(std::uint8_t code, Bytes value) {  // IAC SB COM-PORT code value(IAC doubled) IAC SE
  Bytes out = {kIac, kSb, kOptComPort, code};
  TelnetSession::escape(value, out);
  out.insert(out.end(), {kIac, kSe});
  return out;
}

Bytes be32(std::uint32_t v) {
  return {static_cast<std::uint8_t>(v >> 24), static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8),
          static_cast<std::uint8_t>(v)};
}

Output feed_all(TelnetSession& t, const Bytes& in) {
  Output out;
  std::size_t at = 0;
  while (at < in.size()) at += t.feed(std::span<const std::uint8_t>(in).subspan(at), out);
  return out;
}

TEST(Rfc2217Telnet, GreetingAsksForBinaryAndSgaBothWays) {
  TelnetSession t(115200);
  EXPECT_EQ(t.greeting(), (Bytes{kIac, kWill, kOptBinary, kIac, kDo, kOptBinary, kIac, kWill, kOptSga, kIac, kDo,
                                 kOptSga}));
  // The client's answers to our requests are acknowledgements: no reply, options on.
  auto out = feed_all(t, {kIac, kDo, kOptBinary, kIac, kWill, kOptBinary, kIac, kWill, kOptSga, kIac, kDo, kOptSga});
  EXPECT_TRUE(out.reply.empty());
  EXPECT_TRUE(t.ours_on(kOptBinary) && t.theirs_on(kOptBinary) && t.ours_on(kOptSga) && t.theirs_on(kOptSga));
}

TEST(Rfc2217Telnet, ComPortOptionAgreedEchoAndUnknownRefused) {
  TelnetSession t(115200);
  // pyserial opens with DO ECHO, WILL SGA, DO SGA, DO COM-PORT, WILL COM-PORT.
  auto out = feed_all(t, {kIac, kDo, kOptEcho, kIac, kDo, kOptComPort, kIac, kWill, kOptComPort, kIac, kWill, 31});
  EXPECT_EQ(out.reply, (Bytes{kIac, kWont, kOptEcho, kIac, kWill, kOptComPort, kIac, kDo, kOptComPort, kIac, kDont,
                              31}));
  EXPECT_TRUE(t.com_port());
  EXPECT_TRUE(out.data.empty());
  // Asked again: already on, no reply (no negotiation loop). Turned off: acknowledged.
  EXPECT_TRUE(feed_all(t, {kIac, kWill, kOptComPort}).reply.empty());
  EXPECT_EQ(feed_all(t, {kIac, kWont, kOptComPort}).reply, (Bytes{kIac, kDont, kOptComPort}));
  EXPECT_FALSE(t.com_port());
}

TEST(Rfc2217Telnet, SetBaudrateAppliesAndIsEchoedAQueryAnswersIt) {
  TelnetSession t(115200);
  auto out = feed_all(t, sub(1, be32(921600)));
  EXPECT_TRUE(out.baud_changed);
  EXPECT_EQ(t.settings().baud, 921600u);
  EXPECT_EQ(out.reply, sub(101, be32(921600)));
  out = feed_all(t, sub(1, be32(0)));  // 0: what is it now?
  EXPECT_FALSE(out.baud_changed);
  EXPECT_EQ(out.reply, sub(101, be32(921600)));
  // A baud whose bytes include 255 travels IAC-doubled both ways.
  out = feed_all(t, sub(1, be32(0x0001C2FF)));
  EXPECT_EQ(t.settings().baud, 0x0001C2FFu);
  EXPECT_EQ(out.reply, sub(101, be32(0x0001C2FF)));
}

TEST(Rfc2217Telnet, DataBeforeAndAfterABaudChangeAreSeparated) {
  TelnetSession t(115200);
  Bytes in = {'#', '1'};
  auto set = sub(1, be32(9600));
  in.insert(in.end(), set.begin(), set.end());
  in.insert(in.end(), {'Q', '\r'});
  Output first;
  std::size_t n = t.feed(in, first);
  EXPECT_EQ(n, 2 + set.size());
  EXPECT_EQ(first.data, (Bytes{'#', '1'}));  // heard at 115200
  Output second;
  EXPECT_EQ(t.feed(std::span<const std::uint8_t>(in).subspan(n), second), 2u);
  EXPECT_EQ(second.data, (Bytes{'Q', '\r'}));  // heard at 9600
  EXPECT_EQ(t.settings().baud, 9600u);
}

TEST(Rfc2217Telnet, LineSettingsAcceptedInRangeElseTheCurrentValue) {
  TelnetSession t(115200);
  EXPECT_EQ(feed_all(t, sub(2, {8})).reply, sub(102, {8}));
  EXPECT_EQ(feed_all(t, sub(2, {7})).reply, sub(102, {7}));
  EXPECT_EQ(feed_all(t, sub(2, {9})).reply, sub(102, {7}));  // refused: pyserial sees another value
  EXPECT_EQ(feed_all(t, sub(3, {3})).reply, sub(103, {3}));
  EXPECT_EQ(feed_all(t, sub(3, {0})).reply, sub(103, {3}));
  EXPECT_EQ(feed_all(t, sub(4, {2})).reply, sub(104, {2}));
  EXPECT_EQ(feed_all(t, sub(4, {7})).reply, sub(104, {2}));
  EXPECT_EQ(t.settings().data_bits, 7);
  EXPECT_EQ(t.settings().parity, 3);
  EXPECT_EQ(t.settings().stop_bits, 2);
}

TEST(Rfc2217Telnet, SetControlSetsAreEchoedRequestsAnswered) {
  TelnetSession t(115200);
  EXPECT_EQ(feed_all(t, sub(5, {1})).reply, sub(105, {1}));   // no flow control
  EXPECT_EQ(feed_all(t, sub(5, {9})).reply, sub(105, {9}));   // DTR off
  EXPECT_EQ(feed_all(t, sub(5, {7})).reply, sub(105, {9}));   // DTR? off
  EXPECT_EQ(feed_all(t, sub(5, {11})).reply, sub(105, {11})); // RTS on
  EXPECT_EQ(feed_all(t, sub(5, {10})).reply, sub(105, {11}));
  EXPECT_EQ(feed_all(t, sub(5, {5})).reply, sub(105, {5}));   // BREAK on
  EXPECT_EQ(feed_all(t, sub(5, {4})).reply, sub(105, {5}));
  EXPECT_EQ(feed_all(t, sub(5, {0})).reply, sub(105, {1}));
  EXPECT_TRUE(feed_all(t, sub(5, {99})).reply.empty());
  EXPECT_FALSE(t.settings().dtr);
  EXPECT_TRUE(t.settings().brk);
}

TEST(Rfc2217Telnet, PurgeNotifyMasksSignatureFlowControl) {
  TelnetSession t(115200);
  auto out = feed_all(t, sub(12, {1}));
  EXPECT_TRUE(out.purge_to_client);
  EXPECT_EQ(out.reply, sub(112, {1}));
  out = feed_all(t, sub(12, {2}));
  EXPECT_FALSE(out.purge_to_client);  // the transmit side: bytes already went to the bus
  EXPECT_EQ(out.reply, sub(112, {2}));
  EXPECT_EQ(feed_all(t, sub(7, {})).reply, sub(107, {TelnetSession::kModemState}));
  EXPECT_EQ(feed_all(t, sub(6, {})).reply, sub(106, {TelnetSession::kLineState}));
  EXPECT_EQ(feed_all(t, sub(11, {0x30})).reply, sub(111, {0x30}));
  EXPECT_EQ(feed_all(t, sub(7, {})).reply, sub(107, {TelnetSession::kModemState & 0x30}));
  EXPECT_EQ(feed_all(t, sub(10, {0})).reply, sub(110, {0}));
  EXPECT_EQ(feed_all(t, sub(0, {})).reply, sub(100, {'l', 's', 's', '-', 'e', 'm', 'u'}));
  EXPECT_TRUE(feed_all(t, sub(0, {'p', 'y'})).reply.empty());
  EXPECT_TRUE(feed_all(t, sub(8, {})).reply.empty());
  EXPECT_TRUE(t.suspended());
  feed_all(t, sub(9, {}));
  EXPECT_FALSE(t.suspended());
}

TEST(Rfc2217Telnet, IacInDataBothWaysAndOtherCommandsIgnored) {
  TelnetSession t(115200);
  auto out = feed_all(t, {'a', kIac, kIac, 'b', kIac, 241 /* NOP */, 'c', kIac, 246 /* AYT */});
  EXPECT_EQ(out.data, (Bytes{'a', kIac, 'b', 'c'}));
  EXPECT_TRUE(out.reply.empty());
  Bytes esc;
  TelnetSession::escape(Bytes{1, kIac, 2, kIac, kIac}, esc);
  EXPECT_EQ(esc, (Bytes{1, kIac, kIac, 2, kIac, kIac, kIac, kIac}));
}

TEST(Rfc2217Telnet, ByteByByteIsTheSameAsAtOnce) {
  Bytes in = {'#', '5', kIac, kDo, kOptComPort};
  for (const Bytes& part : {sub(1, be32(57600)), sub(5, {8}), Bytes{'Q', kIac, kIac, '\r'}, sub(12, {3})})
    in.insert(in.end(), part.begin(), part.end());
  TelnetSession whole(115200), bytes(115200);
  Output a = feed_all(whole, in);
  Output b;
  for (std::uint8_t c : in) {
    Output one;
    bytes.feed(Bytes{c}, one);
    b.data.insert(b.data.end(), one.data.begin(), one.data.end());
    b.reply.insert(b.reply.end(), one.reply.begin(), one.reply.end());
  }
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(a.reply, b.reply);
  EXPECT_EQ(whole.settings().baud, 57600u);
  EXPECT_EQ(bytes.settings().baud, 57600u);
}

TEST(Rfc2217Telnet, BadInputIsBoundedAndNeverFatal) {
  TelnetSession t(115200);
  // An overlong subnegotiation is ignored whole; what follows is data again.
  Bytes in = {kIac, kSb, kOptComPort, 1};
  in.insert(in.end(), 1000, 7);
  in.insert(in.end(), {kIac, kSe, 'o', 'k'});
  auto out = feed_all(t, in);
  EXPECT_TRUE(out.reply.empty());
  EXPECT_EQ(out.data, (Bytes{'o', 'k'}));
  EXPECT_EQ(t.settings().baud, 115200u);
  // A subnegotiation cut by another command: dropped, the command taken.
  out = feed_all(t, {kIac, kSb, kOptComPort, 1, 0, kIac, kDo, kOptSga, 'x'});
  EXPECT_EQ(out.reply, (Bytes{kIac, kWill, kOptSga}));
  EXPECT_EQ(out.data, (Bytes{'x'}));
  // Short SET-BAUDRATE, another option's subnegotiation, unknown commands: ignored.
  EXPECT_TRUE(feed_all(t, sub(1, {0, 1})).reply.empty());
  EXPECT_TRUE(feed_all(t, {kIac, kSb, 24, 0, 'v', 't', kIac, kSe}).reply.empty());
  EXPECT_TRUE(feed_all(t, sub(77, {1})).reply.empty());
  std::mt19937 rng(7);
  Bytes noise(20000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  feed_all(t, noise);  // must not crash or hang; the settings stay valid
  EXPECT_GT(t.settings().baud, 0u);
  EXPECT_TRUE(t.settings().data_bits >= 5 && t.settings().data_bits <= 8);
}

}  // namespace
}  // namespace lss::io::rfc2217
