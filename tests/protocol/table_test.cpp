// Command table tests: the self-check (and that it catches bad tables), every
// row parsed and formatted, lookup rules, and the Markdown listing.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "protocol/command.hpp"
#include "protocol/markdown.hpp"
#include "protocol/parser.hpp"
#include "protocol/reply.hpp"
#include "tests/protocol/parse_util.hpp"

namespace lss::protocol {
namespace {

using test::parse_all;

TEST(CommandTable, SelfCheckPasses) { EXPECT_EQ(self_check(), ""); }

std::vector<CommandSpec> rows_copy() {
  const auto t = command_table();
  return {t.begin(), t.end()};
}
std::vector<ModifierSpec> mods_copy() {
  const auto m = modifier_table();
  return {m.begin(), m.end()};
}

TEST(CommandTable, CheckerAcceptsTheRealTableAsASpan) {
  EXPECT_EQ(check_table(rows_copy(), mods_copy(), true), "");
}

TEST(CommandTable, CheckerCatchesDuplicate) {
  auto rows = rows_copy();
  rows.push_back(*find_command("QD"));
  EXPECT_NE(check_table(rows, mods_copy(), true).find("duplicate"), std::string::npos);
}

TEST(CommandTable, CheckerCatchesShadowedRow) {
  auto rows = rows_copy();
  CommandSpec shadow = *find_command("EM");
  shadow.letters = "EMT";  // `#5EMTrue` would no longer reach EM
  shadow.summary = "x";
  rows.push_back(shadow);
  EXPECT_NE(check_table(rows, mods_copy(), true).find("shadows"), std::string::npos);
}

TEST(CommandTable, CheckerCatchesMissingCmdAndBadRanges) {
  auto rows = rows_copy();
  std::erase_if(rows, [](const CommandSpec& r) { return r.cmd == Cmd::QVT; });
  EXPECT_NE(check_table(rows, mods_copy(), true).find("no row"), std::string::npos);
  EXPECT_EQ(check_table(rows, mods_copy(), false), "");

  rows = rows_copy();
  rows[0].min = 10;
  rows[0].max = 1;
  EXPECT_NE(check_table(rows, mods_copy(), true).find("min > max"), std::string::npos);

  rows = rows_copy();
  rows[0].letters = "q";
  EXPECT_NE(check_table(rows, mods_copy(), true).find("letters"), std::string::npos);

  rows = rows_copy();
  CommandSpec c = *find_command("CFD");
  c.letters = "C";  // `#5D100C\r` would be read as a bare modifier prefix and lost
  rows.push_back(c);
  EXPECT_NE(check_table(rows, mods_copy(), true).find("prefix of modifier"), std::string::npos);

  auto mods = mods_copy();
  mods.push_back(mods[0]);
  EXPECT_NE(check_table(rows_copy(), mods, true), "");
}

TEST(CommandTable, LookupRules) {
  EXPECT_EQ(find_command("QDT")->cmd, Cmd::QTarget);
  EXPECT_EQ(find_command("QD")->cmd, Cmd::QPosDeg);
  EXPECT_EQ(find_command("QDX"), nullptr);
  EXPECT_EQ(find_command("qd"), nullptr);  // the table is upper case; the parser upper-cases
  EXPECT_EQ(longest_prefix_command("QDTX")->cmd, Cmd::QTarget);
  EXPECT_EQ(longest_prefix_command("QDX")->cmd, Cmd::QPosDeg);
  EXPECT_EQ(longest_prefix_command("EMTRUE")->letters, "EM");
  EXPECT_EQ(longest_prefix_command("XYZ"), nullptr);
  EXPECT_EQ(find_command("RS")->cmd, Cmd::Reset);
  EXPECT_EQ(spec_of(Cmd::Reset).letters, "RESET");
  EXPECT_EQ(spec_of(Cmd::MoveDeg).letters, "D");
  EXPECT_EQ(find_command("CIPE"), nullptr);  // IPE has no config form
  EXPECT_NE(find_command("QIPE"), nullptr);
  EXPECT_EQ(find_modifier("SD")->mod, Mod::SD);
  EXPECT_EQ(modifier_spec(Mod::CL).letters, "CL");
}

TEST(CommandTable, EveryCmdWithARowMapsBack) {
  for (unsigned c = 0; c < static_cast<unsigned>(Cmd::Count_); ++c) {
    const Cmd cmd = static_cast<Cmd>(c);
    if (!has_row(cmd)) continue;
    EXPECT_EQ(spec_of(cmd).cmd, cmd) << c;
  }
}

TEST(CommandTable, SessionEffectsFollowDesign) {
  for (const char* l : {"CLED", "CO", "CAR", "CAS", "CAH", "CAA", "CAD", "CG", "CSD", "CSR", "CEM", "CFPC", "CLB"})
    EXPECT_TRUE(find_command(l)->changes_session) << l;
  for (const char* l : {"CID", "CB", "CFD", "CRC"}) EXPECT_FALSE(find_command(l)->changes_session) << l;
}

/// A value the row accepts unchanged.
std::int32_t valid_value(const CommandSpec& r) {
  if (r.min <= 0 && r.max >= 0) return r.min < 0 && r.max > 0 ? -1 : 0;
  return r.min;
}

TEST(CommandTable, EveryRowParses) {
  for (const CommandSpec& r : command_table()) {
    std::string line = "#7" + std::string(r.letters);
    std::string expected = "7 " + std::string(r.letters);
    if (r.value_use != ValueUse::None) {
      const std::int32_t v = valid_value(r);
      line += std::to_string(v);
      expected += " " + std::to_string(v);
    }
    const auto frames = parse_all(line + "\r");
    ASSERT_EQ(frames.size(), 1u) << line;
    EXPECT_EQ(frames[0].spec, &r) << line;
    EXPECT_EQ(test::describe(frames), expected);
    if (r.value_use == ValueUse::Required) {
      EXPECT_TRUE(parse_all("#7" + std::string(r.letters) + "\r").empty()) << r.letters << " needs a value";
    } else {
      EXPECT_EQ(parse_all("#7" + std::string(r.letters) + "\r").size(), 1u) << r.letters;
    }
    // lower case parses the same
    std::string lower = line;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_EQ(test::describe(parse_all(lower + "\r")), expected);
  }
}

TEST(CommandTable, EveryModifierOfEveryActionParses) {
  for (const CommandSpec& r : command_table()) {
    for (const ModifierSpec& m : modifier_table()) {
      const std::string line = "#3" + std::string(r.letters) + "1000" + std::string(m.letters) + "250\r";
      const auto frames = parse_all(line);
      if ((r.modifiers & mod_bit(m.mod)) != 0) {
        ASSERT_EQ(frames.size(), 1u) << line;
        EXPECT_EQ(frames[0].modifier(m.mod), 250) << line;
      } else {
        for (const Frame& f : frames) EXPECT_EQ(f.modifier_count, 0) << line;
      }
    }
  }
}

TEST(CommandTable, EveryQueryRowFormats) {
  for (const CommandSpec& r : command_table()) {
    if (r.kind != Kind::Query) continue;
    EXPECT_EQ(r.reply, r.letters);
    EXPECT_EQ(format_reply(9, r.reply, -42).view(), "*9" + std::string(r.reply) + "-42\r");
    EXPECT_EQ(format_reply(9, r.reply).view(), "*9" + std::string(r.reply) + "\r");
  }
}

TEST(CommandTable, MarkdownListsEveryRow) {
  const std::string md = command_table_markdown();
  for (const CommandSpec& r : command_table())
    EXPECT_NE(md.find("| `" + std::string(r.letters) + "` |"), std::string::npos) << r.letters;
  for (const ModifierSpec& m : modifier_table())
    EXPECT_NE(md.find("| `" + std::string(m.letters) + "` | modifier"), std::string::npos) << m.letters;
}

}  // namespace
}  // namespace lss::protocol
