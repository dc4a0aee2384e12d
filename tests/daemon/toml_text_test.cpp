// The guard in front of toml++ 3.3.0 (emulator/toml_text.hpp): it refuses the
// non-ASCII characters toml++ would test for whitespace (undefined behaviour
// there), and nothing a valid document may hold elsewhere.
#include "emulator/toml_text.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace lss {
namespace {

std::string utf8(char32_t c) {
  std::string s;
  if (c < 0x80) {
    s += static_cast<char>(c);
  } else if (c < 0x800) {
    s += static_cast<char>(0xC0 | (c >> 6));
    s += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    s += static_cast<char>(0xE0 | (c >> 12));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (c & 0x3F));
  }
  return s;
}

struct Refusal {
  std::string what;
  toml::source_index line = 0, column = 0;
};

std::optional<Refusal> guard(const std::string& text) {
  try {
    check_toml_characters(text, "t.toml");
    return std::nullopt;
  } catch (const toml::parse_error& e) {
    return Refusal{std::string(e.description()), e.source().begin.line, e.source().begin.column};
  }
}

const std::string kDegree = utf8(0xB0);  // U+00B0, one that toml++ 3.3.0 mishandles

// Whether this binary can ask toml++ itself about code point c outside strings. Where toml++
// is compiled into our objects (TOML_HEADER_ONLY: the clang tree of the sanitizer and fuzz
// legs, under UBSan), the code points for which toml++ 3.3.0's
// is_non_ascii_horizontal_whitespace() reaches __builtin_unreachable() abort the test (from its
// table: U+00A1-U+0499, U+2C5E-U+2FFF, U+3001-U+3057, U+FB26-U+FEFE), so there only the others
// are compared; the build that links Debian's library compares them all.
bool toml_answer_defined(char32_t c) {
#if TOML_HEADER_ONLY
  const auto in = [c](char32_t lo, char32_t hi) { return c >= lo && c <= hi; };
  return !(in(0xA1, 0x499) || in(0x2C5E, 0x2FFF) || in(0x3001, 0x3057) || in(0xFB26, 0xFEFE));
#else
  (void)c;
  return true;
#endif
}

TEST(TomlText, RefusesANonAsciiCharacterOutsideStringsAtItsLineAndColumn) {
  const auto r = guard("timing = \"real\"\nambient = 25 " + kDegree + "C\n");
  ASSERT_TRUE(r);
  EXPECT_NE(r->what.find("non-ASCII character outside a string"), std::string::npos) << r->what;
  EXPECT_EQ(r->line, 2u);
  EXPECT_EQ(r->column, 14u);
  // In a bare key and in a table header too.
  EXPECT_TRUE(guard("temp" + kDegree + " = 1\n"));
  EXPECT_TRUE(guard("[bus" + kDegree + "]\n"));
  EXPECT_TRUE(guard("x = [1, " + kDegree + "]\n"));
  // A quote inside a bare value opens no string: toml++ reads on to the next
  // terminator, testing each character (found by fuzz_front_ends: `mv = 1"...`).
  for (const std::string& doc : {"mv = 1\"" + kDegree + "\"\n", "x = 1.\"" + kDegree + "\"\n",
                                 "x = true\"" + kDegree + "\"\n", "x = \"a\"\"" + kDegree + "\"\n",
                                 "x = [1\"" + kDegree + "\"]\n",
                                 // Nor does a bracket or a brace (found by fuzz_front_ends: `x = 1520\0...{"...`).
                                 std::string("x = 1520\0{\"", 11) + kDegree + "\"}\n", "x = 1{\"" + kDegree + "\" = 1}\n",
                                 "x = 1[\"" + kDegree + "\"]\n", "x = tru'" + kDegree + "'\n", "x = =\"" + kDegree + "\"\n",
                                 "x = 1979-05-27 07\"" + kDegree + "\"\n"})
    EXPECT_TRUE(guard(doc)) << doc;
}

TEST(TomlText, ColumnsCountCodePointsAsTomlDoes) {
  const auto r = guard("a = \"" + kDegree + kDegree + "\" " + kDegree + "\n");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->column, 10u);
}

TEST(TomlText, LetsThroughNonAsciiInStringsCommentsAndQuotedKeys) {
  for (const std::string& doc : {
           "name = \"arm " + kDegree + "\"\n",
           "name = 'arm " + kDegree + "'\n",
           "# 25 " + kDegree + "C\nx = 1 # " + kDegree + "\n",
           "\"k" + kDegree + "\" = 1\n'l" + kDegree + "' = 2\n",
           "s = \"\\\"" + kDegree + "\\\\\"\n",                // escapes do not end a string
           "s = \"\"\"\n" + kDegree + " \"q\" \"\"" + kDegree + "\"\" \"\"\"\n",  // one and two quotes inside
           "s = '''" + kDegree + "\\\n" + kDegree + "'''\n",  // no escapes in a literal string
           "s = ''''" + kDegree + "' ''''\n",                 // quotes at both ends
           "s = \"\"\"a\\\\\"\"\"\nt = '" + kDegree + "'\n",  // an escaped backslash before the end
           "s = \"\"\"a \\\n   b" + kDegree + "\"\"\"\n",     // ASCII first after the line-ending backslash
           "\xEF\xBB\xBFx = \"" + kDegree + "\"\n",          // a byte order mark
           // Quoted keys and strings wherever TOML has them.
           "a.\"b" + kDegree + "\" = 1\nc . 'd" + kDegree + "' = 2\n1.\"e" + kDegree + "\" = 3\n",
           "[a.\"b" + kDegree + "\"]\nx = 1\n[[\"t" + kDegree + "\"]]\n[['u" + kDegree + "'.v]]\n",
           "x = { \"k" + kDegree + "\" = 1, 'l' = \"v" + kDegree + "\", m = { n = '" + kDegree + "' } }\n",
           "y = [ \"a" + kDegree + "\",\n  'b" + kDegree + "', # c" + kDegree + "\n  \"c\" ]\nz = [[\"" + kDegree +
               "\"], [ '" + kDegree + "' ]]\n",
       }) {
    EXPECT_FALSE(guard(doc)) << doc << ": " << guard(doc)->what;
    EXPECT_NO_THROW(parse_toml(doc, "t.toml")) << doc;
  }
}

TEST(TomlText, RefusesNonAsciiFirstAfterALineEndingBackslash) {
  const auto r = guard("s = \"\"\"a \\\n\n   " + kDegree + "C\"\"\"\n");
  ASSERT_TRUE(r);
  EXPECT_NE(r->what.find("line-ending backslash"), std::string::npos) << r->what;
  EXPECT_NE(r->what.find("escape"), std::string::npos) << r->what;
  EXPECT_EQ(r->line, 3u);
  EXPECT_EQ(r->column, 4u);
  // And right after a backslash (no escape TOML knows).
  EXPECT_TRUE(guard("s = \"\"\"a \\" + kDegree + "\"\"\"\n"));
  // What it asks for reads: the escape.
  EXPECT_NO_THROW(parse_toml("s = \"\"\"a \\\n   \\u00B0C\"\"\"\n", "t.toml"));
}

// The guard refuses outside strings only what TOML forbids there: for every
// non-ASCII code point in the basic plane (sampled) and every place in a few documents,
// a document it refuses for that reason is one toml++ refuses too (where toml++'s
// answer is undefined, Debian's library happens to answer "not whitespace").
TEST(TomlText, NeverRefusesWhatTomlAcceptsOutsideTheDocumentedCase) {
  const std::vector<std::string> docs = {"a = 1@\n", "@a = 1\n", "a = @1\n", "[t@]\nb = 2\n", "x = [1,@2]\n",
                                         "y = { z = 1 @}\n", "w = 1.5@ # c\n", "v = \"s\"@\n"};
  // Every 17th code point, and the edges of the ranges toml++ 3.3.0 mishandles.
  std::vector<char32_t> points = {0xA0, 0xA1, 0x499, 0x49A, 0x2E7D, 0x2E7E, 0x3000, 0x3277, 0xFB06, 0xFEFE, 0xFEFF};
  for (char32_t c = 0x80; c <= 0xFFFD; c += 17)
    if (c < 0xD800 || c > 0xDFFF) points.push_back(c);
  int refused = 0;
  for (const char32_t c : points) {
    for (const std::string& d : docs) {
      std::string doc = d;
      doc.replace(doc.find('@'), 1, utf8(c));
      if (!guard(doc) || !toml_answer_defined(c)) continue;
      ++refused;
      bool parsed = true;
      try {
        (void)toml::parse(std::string_view(doc), std::string_view("t.toml"));
      } catch (const toml::parse_error&) {
        parsed = false;
      }
      ASSERT_FALSE(parsed) << "U+" << std::hex << static_cast<std::uint32_t>(c) << " in " << d;
    }
  }
  EXPECT_GT(refused, 0);
  // In strings, comments and quoted keys it lets every one through.
  const std::vector<std::string> held = {"a = \"@\"\n",    "a = '@'\n",    "# @\na = 1\n",     "a = \"\"\"\n@\"\"\"\n",
                                         "a = '''@'''\n",  "\"@\" = 1\n",  "a = 1 # @\n",      "a = [\"x\", # @\n]\n",
                                         "a.\"@\" = 1\n",  "[t.'@']\n",    "x = { \"@\" = 1 }\n", "y = [\n\"@\"]\n",
                                         "z = [1, '@']\n",  "x = { a = 1, b = \"@\" }\n", "d = 1979-05-27 # @\n",
                                         "t = [true,\"@\"]\n", "u = [[1],[\"@\"]]\n"};
  for (const char32_t c : points) {
    for (const std::string& d : held) {
      std::string doc = d;
      doc.replace(doc.find('@'), 1, utf8(c));
      ASSERT_FALSE(guard(doc)) << "U+" << std::hex << static_cast<std::uint32_t>(c) << " in " << d;
    }
  }
}

TEST(TomlText, ParseTomlReadsAValidDocument) {
  const toml::table t = parse_toml("[bus]\nname = \"arm " + kDegree + "\"\n", "t.toml");
  EXPECT_EQ(t["bus"]["name"].value<std::string>(), "arm " + kDegree);
  EXPECT_THROW(parse_toml("a = ", "t.toml"), toml::parse_error);  // toml++'s own errors still come through
}

}  // namespace
}  // namespace lss
