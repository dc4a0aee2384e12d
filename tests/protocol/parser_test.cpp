// Parser tests: every example string of the protocol page, sloppy input of
// DESIGN.md, group lines, longest match, value choices, garbage/resync, bounds,
// and byte-by-byte vs chunked feeding.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "protocol/parser.hpp"
#include "tests/protocol/parse_util.hpp"

namespace lss::protocol {
namespace {

using test::describe;
using test::parse_all;

struct Case {
  const char* input;     // bytes sent (C escapes)
  const char* expected;  // describe() of the frames, "" = none
};

void PrintTo(const Case& c, std::ostream* os) { *os << '"' << c.input << '"'; }

class ParseCase : public ::testing::TestWithParam<Case> {};

TEST_P(ParseCase, YieldsExpectedFrames) {
  const Case& c = GetParam();
  EXPECT_EQ(describe(parse_all(c.input)), c.expected) << "input: " << c.input;
}

// Every command example of reference/lss-protocol.txt, in page order.
// Page typos follow DESIGN.md's rulings (see docs/protocol-notes.md).
INSTANTIATE_TEST_SUITE_P(ProtocolPage, ParseCase, ::testing::Values(
    Case{"#5PD1443\r", "5 PD 1443"},  // the page's first example: 144.3 degrees
    Case{"#5P1456T1263\r", "5 P 1456 T=1263"},
    Case{"#5QD\r", "5 QD"},
    Case{"#5CO-50\r", "5 CO -50"},
    Case{"#5CSR20\r", "5 CSR 20"},
    Case{"#5SR4\r", "5 SR 4"},
    Case{"#5QSR\r", "5 QSR"},
    Case{"#5QSR1\r", "5 QSR 1"},
    Case{"#1D-300\r#1D2100\r#1D-4200\r#1D4800\r#1D3300\r",
         "1 D -300 | 1 D 2100 | 1 D -4200 | 1 D 4800 | 1 D 3300"},
    Case{"#5L\r", "5 L"},
    Case{"#254L\r", "254 L"},
    Case{"#5H\r", "5 H"},
    Case{"#5P1500T2500\r", "5 P 1500 T=2500"},
    Case{"#5P1500S750\r", "5 P 1500 S=750"},
    Case{"#5D0SD180\r", "5 D 0 SD=180"},
    Case{"#5QS\r", "5 QS"},
    Case{"#5MD123\r", "5 MD 123"},
    Case{"#5O2400\r", "5 O 2400"},
    Case{"#5QO\r", "5 QO"},
    Case{"#5CO-24\r", "5 CO -24"},
    Case{"#5AR1800\r", "5 AR 1800"},
    Case{"#5QAR\r", "5 QAR"},
    Case{"#5O-1200\r", "5 O -1200"},
    Case{"#5P2334\r", "5 P 2334"},
    Case{"#5QP\r", "5 QP"},
    Case{"#5D1456\r", "5 D 1456"},
    Case{"#5QDT\r", "5 QDT"},
    Case{"#5WD900\r", "5 WD 900"},
    Case{"#5QWD\r", "5 QWD"},
    Case{"#5WR40\r", "5 WR 40"},
    Case{"#5QWR\r", "5 QWR"},
    Case{"#5SD1800\r", "5 SD 1800"},
    Case{"#5QSD\r", "5 QSD"},
    Case{"#5QSD1\r", "5 QSD 1"},
    Case{"#5QSD2\r", "5 QSD 2"},
    Case{"#5QSD3\r", "5 QSD 3"},
    Case{"#5CSD1800\r", "5 CSD 1800"},
    Case{"#5SD45\r", "5 SD 45"},  // under SR on the page: a typo for SR45, parsed as written
    Case{"#5QSR2\r", "5 QSR 2"},
    Case{"#5QSR3\r", "5 QSR 3"},
    Case{"#5CSR45\r", "5 CSR 45"},
    Case{"#5LED3\r", "5 LED 3"},
    Case{"#5QLED\r", "5 QLED"},
    Case{"#5G-1\r", "5 G -1"},
    Case{"#5QG\r", "5 QG"},
    Case{"#5CG-1\r", "5 CG -1"},
    Case{"#254QID\r", "254 QID"},
    Case{"#4CID5\r", "4 CID 5"},
    Case{"#5QB\r", "5 QB"},
    Case{"#5CB9600\r", "5 CB 9600"},
    Case{"#5QFD\r", "5 QFD"},
    Case{"#5CD64\r", ""},  // copy-paste error for CFD64 (ruling): no such command, silence
    Case{"#5CFD64\r", "5 CFD 64"},
    Case{"#5CFD\r", "5 CFD"},  // no value: clears the first position
    Case{"#5QMS\r", "5 QMS"},
    Case{"#5QN\r", "5 QN"},
    Case{"#5QF\r", "5 QF"},
    Case{"#5Q\r", "5 Q"},
    Case{"#5Q1\r", "5 Q 1"},  // safe-mode reason
    Case{"#5QV\r", "5 QV"},
    Case{"#5QT\r", "5 QT"},
    Case{"#5QC\r", "5 QC"},
    Case{"#5CRC1\r", "5 CRC 1"},
    Case{"#5CRC2\r", "5 CRC 2"},
    Case{"#5CRC\r", "5 CRC"},
    Case{"#5CRC3\r", "5 CRC 3"},
    Case{"#5RESET\r", "5 RESET"},
    Case{"#5RS\r", "5 RS"},
    Case{"#5DEFAULT\r#5CONFIRM\r", "5 DEFAULT | 5 CONFIRM"},
    Case{"#5UPDATE\r#5CONFIRM\r", "5 UPDATE | 5 CONFIRM"},
    Case{"#5AS-2\r", "5 AS -2"},
    Case{"#5QAS\r", "5 QAS"},
    Case{"#5CAS\r", "5 CAS"},  // page: writes the (session) value to memory
    Case{"#5AH3\r", "5 AH 3"},
    Case{"#5QAH\r", "5 QAH"},
    Case{"#5CAH2\r", "5 CAH 2"},
    Case{"#5AA30\r", "5 AA 30"},
    Case{"#5QA\r", ""},    // §A3 typo for QAA (ruling): unknown, silence
    Case{"#5CA30\r", ""},  // §A3 typo for CAA
    Case{"#5QAA\r#5CAA30\r", "5 QAA | 5 CAA 30"},
    Case{"#5AD8\r", "5 AD 8"},
    Case{"#5CD8\r", ""},   // §A4 typo for CAD
    Case{"#5QAD\r#5CAD8\r", "5 QAD | 5 CAD 8"},
    Case{"#5EM0\r#5EM1\r", "5 EM 0 | 5 EM 1"},
    Case{"#5CLB0\r#5CLB1\r#5CLB2\r#5CLB12\r#5CLB48\r#5CLB63\r",
         "5 CLB 0 | 5 CLB 1 | 5 CLB 2 | 5 CLB 12 | 5 CLB 48 | 5 CLB 63"},
    Case{"#5D1423CH400\r", "5 D 1423 CH=400"},
    Case{"#5D1423CL400\r", "5 D 1423 CL=400"},
    Case{"#0Q\r#0QID\r", "0 Q | 0 QID"}));

// DESIGN.md's sloppy input and firmware-370 group lines.
INSTANTIATE_TEST_SUITE_P(Sloppy, ParseCase, ::testing::Values(
    Case{"#5qd\r", "5 QD"},
    Case{"#5d-300sd90\r", "5 D -300 SD=90"},
    Case{"#1 D123 SD200\r", "1 D 123 SD=200"},
    Case{" #1 D 123\t\r", "1 D 123"},
    Case{"#5QD\n", "5 QD"},
    Case{"#5QD\r\n#6QD\r\n", "5 QD | 6 QD"},
    Case{"\r\n\r\n\n#5QD\r\r\r", "5 QD"},
    Case{"#5D100#6QD\r", "5 D 100 | 6 QD"},
    Case{"#0QD#5QD#10QD\r", "0 QD | 5 QD | 10 QD"},
    Case{"#0QD0QC0\r", "0 QD 0 | 0 QC 0"},
    Case{"#3QD0QC0QV0QT0\r", "3 QD 0 | 3 QC 0 | 3 QV 0 | 3 QT 0"},
    Case{"#5EMTrue\r", "5 EM 1"},
    Case{"#5EMFalse\r", "5 EM 0"},
    Case{"#5emtrue\r", "5 EM 1"},
    Case{"#5CEMFalse\r", "5 CEM 0"},
    Case{"#5EMYes\r", ""},
    Case{"#5LEDTrue\r", ""},  // words only where the range is exactly 0..1
    Case{"#5EMTrue5\r", ""},
    Case{"#005QD\r", "5 QD"}));

// Longest match and modifiers.
INSTANTIATE_TEST_SUITE_P(LongestMatch, ParseCase, ::testing::Values(
    Case{"#5QDT\r", "5 QDT"},                  // QDT is a row: beats QD + "T"
    Case{"#5QD1\r", "5 QD 1"},                 // digits are the query modifier
    Case{"#5QD3\r", "5 QD 3"},
    Case{"#5QD4\r", ""},                       // query modifier out of range: silence
    Case{"#5QSD2\r", "5 QSD 2"},
    Case{"#5QF2\r", "5 QF 2"},
    Case{"#254QID150\r", "254 QID 150"},       // delayed reply for scans
    Case{"#5SD1800\r", "5 SD 1800"},           // SD alone: the max-speed action
    Case{"#5D100SD50\r", "5 D 100 SD=50"},     // SD after D: the modifier
    Case{"#5MD-50SD30T900\r", "5 MD -50 SD=30 T=900"},
    Case{"#5D1423CH400CL500T2000SD90\r", "5 D 1423 CH=400 CL=500 T=2000 SD=90"},
    Case{"#5D100T50T70\r", "5 D 100 T=70"},    // a repeated modifier: the last wins
    Case{"#5P1500SD100\r", "5 P 1500 | 5 SD 100"},  // P takes S, not SD: SD is a new command
    Case{"#5P1500S500T900\r", "5 P 1500 S=500 T=900"},
    Case{"#5WD900CH300\r", "5 WD 900 CH=300"},
    Case{"#5WR10T100\r", "5 WR 10"},           // WR takes no T: "T100" is no command of its own
    Case{"#5D100CO5\r", "5 D 100 | 5 CO 5"},   // C could start CH/CL; "CO" is a new command
    Case{"#5D100C5\r", "5 D 100"},             // "C" is no command
    Case{"#5D100T\r", "5 D 100"},              // a modifier without a value is ignored
    Case{"#5D100T-\r", ""},                    // ... a bare sign is malformed
    Case{"#5D100T-5\r", ""},                   // modifier out of range: the frame is ignored
    Case{"#5D100CONFIRM\r", "5 D 100 | 5 CONFIRM"},  // 'O' ends the modifier hope: a new command
    Case{"#5D100S\r", "5 D 100"},              // "S" (prefix of SD) is no command: dropped
    Case{"#0QDQC\r", ""}));                    // letters without a value between: no split

// Value choices (documented in docs/protocol-notes.md).
INSTANTIATE_TEST_SUITE_P(Values, ParseCase, ::testing::Values(
    Case{"#5D12.5\r", ""},               // decimals: malformed, silence
    Case{"#5D+300\r", "5 D 300"},
    Case{"#5D-\r", ""},                  // sign without digits
    Case{"#5D-QD\r", ""},
    Case{"#5D--3\r", ""},
    Case{"#5D3-\r", ""},
    Case{"#5D\r", ""},                   // required value missing
    Case{"#5L100\r", "5 L"},             // a value on a command that takes none is ignored
    Case{"#5RESET5\r", "5 RESET"},
    Case{"#5QDT5\r", ""},                // QDT takes modifier 0 only
    Case{"#5D2147483647\r", "5 D 2147483647"},
    Case{"#5D-2147483648\r", "5 D -2147483648"},
    Case{"#5D2147483648\r", ""},         // beyond 32 bits: malformed
    Case{"#5D-2147483649\r", ""},
    Case{"#5D99999999999999999999999\r", ""},
    Case{"#5P99999999999\r", ""},        // overflow is malformed even on a clamping row
    Case{"#5P3000\r", "5 P 2500"},       // P clamps to its end points
    Case{"#5P100\r", "5 P 500"},
    Case{"#5LED8\r", ""},                // LED out of range: ignored
    Case{"#5CID254\r", ""},
    Case{"#5CB115200\r", "5 CB 115200"},
    Case{"#5CB921600\r", "5 CB 921600"},
    Case{"#5MMD2000\r", "5 MMD 1023"},
    Case{"#5FPC5\r#5QFPC\r#5CFPC7\r", "5 FPC 5 | 5 QFPC | 5 CFPC 7"}));

// IDs.
INSTANTIATE_TEST_SUITE_P(Ids, ParseCase, ::testing::Values(
    Case{"#0QD\r", "0 QD"},
    Case{"#254QD\r", "254 QD"},
    Case{"#255QD\r", "255 QD"},
    Case{"#256QD\r", ""},
    Case{"#99999999QD\r", ""},
    Case{"#QD\r", ""},
    Case{"#-1QD\r", ""},
    Case{"#5\r", ""},
    Case{"#\r", ""}));

TEST(Parser, GarbageBeforeHashIsCountedAndDropped) {
  Parser p;
  const auto frames = parse_all("xyz\x01\xff#5QD\r", &p);
  EXPECT_EQ(describe(frames), "5 QD");
  EXPECT_EQ(p.stats().garbage_bytes, 5u);
  EXPECT_EQ(p.stats().frames, 1u);
  EXPECT_EQ(p.stats().discarded_frames, 0u);
}

TEST(Parser, ResyncsOnHashAfterMalformedFrame) {
  Parser p;
  EXPECT_EQ(describe(parse_all("#5D1.5QD junk #6QD\r#7QD\r", &p)), "6 QD | 7 QD");
  EXPECT_EQ(p.stats().discarded_frames, 1u);
  EXPECT_GT(p.stats().garbage_bytes, 0u);
}

TEST(Parser, RepliesOnTheWireAreGarbage) {
  Parser p;
  EXPECT_EQ(describe(parse_all("*5QD100\r#5QD\r", &p)), "5 QD");
  EXPECT_EQ(p.stats().garbage_bytes, 7u);
}

TEST(Parser, OverlongFrameIsDiscardedThenResyncs) {
  Parser p;
  std::string line = "#5D1";
  line += std::string(200, ' ');
  line += "00\r#5QD\r";
  EXPECT_EQ(describe(parse_all(line, &p)), "5 QD");
  EXPECT_EQ(p.stats().discarded_frames, 1u);
}

TEST(Parser, AMalformedFrameEndingInANonModifierRunCountsEachByteOnce) {
  // Found by fuzz_parser: the value is beyond 32 bits, so the frame is
  // discarded, and "C" (not a modifier of D) was counted a second time.
  Parser p;
  EXPECT_EQ(describe(parse_all("#5D99999999999C\r", &p)), "");
  EXPECT_EQ(p.stats().garbage_bytes, 15u);
  Parser q;
  EXPECT_EQ(describe(parse_all("#5D100C\r", &q)), "5 D 100");
  EXPECT_EQ(q.stats().garbage_bytes, 1u) << "only the C";
}

TEST(Parser, EndlessDigitsStayBoundedAndDiscarded) {
  Parser p;
  std::string line = "#5D" + std::string(100000, '7') + "\r#5QD\r";
  EXPECT_EQ(describe(parse_all(line, &p)), "5 QD");
  EXPECT_EQ(p.stats().discarded_frames, 1u);
  EXPECT_EQ(p.stats().garbage_bytes, 3u + 100000u);  // "#5D" and the digits; the '\r' only ends it
}

TEST(Parser, LongGroupLineIsBoundedPerCommand) {
  std::string line = "#1";
  std::string expected;
  for (int i = 0; i < 40; ++i) {
    line += "QD0";
    expected += std::string(expected.empty() ? "" : " | ") + "1 QD 0";
  }
  EXPECT_EQ(describe(parse_all(line + "\r")), expected);
}

TEST(Parser, ResetForgetsPartialFrame) {
  Parser p;
  parse_all("#5D12", &p);
  p.reset();
  EXPECT_EQ(describe(parse_all("34\r#5QD\r", &p)), "5 QD");
}

TEST(Parser, AtMostOneFramePerByteAndNeverNullSpec) {
  // Random bytes drawn from the protocol's alphabet: nothing crashes, every
  // yielded frame has a row and an ID <= 255.
  std::mt19937 rng(12345);
  const std::string alphabet = "#\r\n 0123456789-+.QDTSCHLMPWROAEGFBIVNqdt*";
  Parser p;
  std::uint64_t frames = 0;
  for (int i = 0; i < 200000; ++i) {
    const char c = i % 5 == 0 ? static_cast<char>(rng() & 0xff) : alphabet[rng() % alphabet.size()];
    if (auto f = p.push(static_cast<std::uint8_t>(c))) {
      ASSERT_NE(f->spec, nullptr);
      ASSERT_LE(f->modifier_count, kMaxModifiers);
      ++frames;
    }
  }
  EXPECT_EQ(p.stats().frames, frames);
  EXPECT_GT(frames, 0u);
}

TEST(Parser, ChunkingDoesNotChangeFrames) {
  const std::string corpus =
      "#5PD1443\r#5P1456T1263\rgarbage#1 D123 SD200\r\n#0QD#5QD#10QD\r#0QD0QC0\r"
      "#5EMTrue\r#5D1423CH400CL300\r#5QDT\r#5D12.5\r#256QD\r#5D99999999999\r\n\n"
      "#254QID150\r#5P1500SD100\r#5D100CO5\r#5CFD\r#5qsd2\r#5WD900CH300\r*5QD1\r#5L\r";
  std::string big;
  for (int i = 0; i < 50; ++i) big += corpus;

  Parser whole;
  std::vector<Frame> expected;
  whole.feed(std::span(reinterpret_cast<const std::uint8_t*>(big.data()), big.size()),
             [&](const Frame& f) { expected.push_back(f); });
  ASSERT_EQ(describe(expected), describe(parse_all(big)));  // push() == feed()

  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    Parser p;
    std::vector<Frame> got;
    std::size_t pos = 0;
    while (pos < big.size()) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 17, big.size() - pos);
      p.feed(std::span(reinterpret_cast<const std::uint8_t*>(big.data() + pos), n),
             [&](const Frame& f) { got.push_back(f); });
      pos += n;
    }
    ASSERT_EQ(describe(got), describe(expected)) << "trial " << trial;
    EXPECT_EQ(p.stats().garbage_bytes, whole.stats().garbage_bytes);
    EXPECT_EQ(p.stats().discarded_frames, whole.stats().discarded_frames);
  }
}

}  // namespace
}  // namespace lss::protocol
