// Runs every golden transcript of tests/transcripts/ through a Bus in virtual
// time (one parameterised test), checks that every row of the command table
// and every modifier appears in some transcript, and that the runner itself
// reports wrong expectations.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "protocol/command.hpp"
#include "protocol/parser.hpp"
#include "tests/bus/transcript.hpp"

namespace fs = std::filesystem;
using namespace lss;

namespace {

std::vector<fs::path> transcript_files() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(LSS_TRANSCRIPT_DIR))
    if (e.path().extension() == ".lss") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string test_name(const testing::TestParamInfo<fs::path>& info) {
  std::string n = info.param.stem().string();
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

}  // namespace

class Transcript : public testing::TestWithParam<fs::path> {};

TEST_P(Transcript, Plays) {
  const auto t = transcript::parse(GetParam());
  ASSERT_FALSE(t.steps.empty()) << GetParam();
  const std::string report = transcript::run(t);
  EXPECT_EQ(report, "") << "\n" << report;
}

// Fast timing is real timing with the wire sped up (bus::kFastTimingFactor): the
// host must receive the same bytes, collision garbage included. The one kind of
// exception is a transcript that times a host write (or a fault's wall-clock
// event) to land during a reply under real timing: the reply is long over
// under fast timing. Each is listed with its reason, and must still differ.
const std::map<std::string, std::string>& timing_exceptions() {
  static const std::map<std::string, std::string> kExceptions = {
      {"write_during_reply", "the second query is written 900 us after the first, during servo 1's reply under "
                             "real timing; under fast timing that reply ended 1.8 us after the first query"},
  };
  return kExceptions;
}

TEST_P(Transcript, SameBytesUnderBothTimings) {
  const auto t = transcript::parse(GetParam());
  const std::string real = transcript::play_output(t, bus::Timing::Real);
  const std::string fast = transcript::play_output(t, bus::Timing::Fast);
  const auto it = timing_exceptions().find(GetParam().stem().string());
  if (it == timing_exceptions().end()) {
    EXPECT_EQ(transcript::escape(fast), transcript::escape(real)) << "fast timing changed what the host receives";
  } else {
    EXPECT_NE(fast, real) << "listed as an exception (" << it->second << ") but the bytes are equal: unlist it";
  }
}

INSTANTIATE_TEST_SUITE_P(Golden, Transcript, testing::ValuesIn(transcript_files()), test_name);

TEST(TranscriptSuite, EveryCommandRowAndModifierAppears) {
  std::set<std::string> seen_rows, seen_mods;
  for (const auto& file : transcript_files()) {
    const auto t = transcript::parse(file);
    for (const auto& text : transcript::host_texts(t)) {
      protocol::Parser parser;
      for (unsigned char c : text) {
        if (auto f = parser.push(c)) {
          seen_rows.insert(std::string(f->spec->letters));
          for (std::uint8_t i = 0; i < f->modifier_count; ++i)
            seen_mods.insert(std::string(protocol::modifier_spec(f->modifiers[i].mod).letters));
        }
      }
    }
  }
  std::string missing;
  for (const auto& row : protocol::command_table())
    if (!seen_rows.count(std::string(row.letters))) missing += " " + std::string(row.letters);
  EXPECT_EQ(missing, "") << "command rows without a transcript:" << missing;
  std::string missing_mods;
  for (const auto& m : protocol::modifier_table())
    if (!seen_mods.count(std::string(m.letters))) missing_mods += " " + std::string(m.letters);
  EXPECT_EQ(missing_mods, "") << "modifiers without a transcript:" << missing_mods;
}

// The runner must fail a wrong transcript, with expected vs got and times.
TEST(TranscriptRunner, ReportsDifferingOutput) {
  const auto t = transcript::parse_text(
      "servos: 5\n@1300ms > #5QID\n< *5QID6 within 2ms\n", "wrong.lss");
  const std::string report = transcript::run(t);
  EXPECT_NE(report.find("outputs differ"), std::string::npos) << report;
  EXPECT_NE(report.find("*5QID5\\r"), std::string::npos) << report;
}

TEST(TranscriptRunner, ReportsMissingOutput) {
  const auto t = transcript::parse_text("servos: 5\n@100ms > #5QID\n< *5QID5 within 2ms\n", "booting.lss");
  const std::string report = transcript::run(t);
  EXPECT_NE(report.find("did not finish, output so far: (nothing)"), std::string::npos) << report;
}

TEST(TranscriptRunner, ReportsStrayOutput) {
  const auto t = transcript::parse_text("servos: 5\n@1300ms > #5QID\n", "stray.lss");
  const std::string report = transcript::run(t);
  EXPECT_NE(report.find("unexpected output"), std::string::npos) << report;
}

TEST(TranscriptRunner, ReportsEarlyOutput) {
  const auto t = transcript::parse_text("servos: 5\n@1300ms > #5QID\n< *5QID5 after 5ms within 10ms\n", "early.lss");
  const std::string report = transcript::run(t);
  EXPECT_NE(report.find("earlier than"), std::string::npos) << report;
}

TEST(TranscriptRunner, RejectsBadFiles) {
  EXPECT_THROW(transcript::parse_text("servos: 5\n@1s bogus\n", "bad.lss"), std::runtime_error);
  EXPECT_THROW(transcript::parse_text("servos: 5\n@1s > #5QD\n@0 > #5QD\n", "back.lss"), std::runtime_error);
  EXPECT_THROW(transcript::parse_text("servos: x\n", "ids.lss"), std::runtime_error);
  EXPECT_THROW(transcript::parse_text("servos: 5\n@1 > #5QD\n", "unit.lss"), std::runtime_error);
}
