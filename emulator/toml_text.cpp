#include "emulator/toml_text.hpp"

#include <memory>
#include <string>

namespace lss {

namespace {

// What the guard looks at, one byte at a time (a TOML document's strings and
// comments, as toml++ delimits them).
enum class In { Code, Comment, Basic, Literal, MultiBasic, MultiLiteral };

bool is_ascii(char c) { return static_cast<unsigned char>(c) < 0x80; }
bool is_continuation(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }
bool is_trimmed(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
// toml++'s ASCII whitespace (is_whitespace): space, tab, and \n \v \f \r.
bool is_whitespace(char c) { return c == ' ' || c == '\t' || (c >= '\n' && c <= '\r'); }

class Scan {
 public:
  Scan(std::string_view text, std::string_view origin) : s_(text), origin_(origin) {}

  void run() {
    In in = In::Code;
    if (s_.starts_with("\xEF\xBB\xBF")) i_ = 3;  // a byte order mark, which toml++ skips
    while (i_ < s_.size()) {
      const char c = s_[i_];
      switch (in) {
        case In::Code:
          in = code(c);
          break;
        case In::Comment:
          if (c == '\n') in = code(c);
          break;
        case In::Basic:
          if (c == '\\' && i_ + 1 < s_.size() && s_[i_ + 1] != '\n') step();  // an escape: \" does not close
          else if (c == '"' || c == '\n') in = end_of_string(c);
          break;
        case In::Literal:
          if (c == '\'' || c == '\n') in = end_of_string(c);
          break;
        case In::MultiBasic:
          if (c == '\\') {
            escape_in_multi_line();
            continue;
          }
          if (closes_triple('"')) in = end_of_string('"');
          break;
        case In::MultiLiteral:
          if (closes_triple('\'')) in = end_of_string('\'');
          break;
      }
      step();
    }
  }

 private:
  // A character outside strings and comments. A quote opens a string only
  // where TOML has a string token, as toml++ reads it: first in a key or a
  // value. Elsewhere (`x = 1"`) toml++ reads it as part of a bare value and
  // goes on testing the characters after it, so they count as outside.
  In code(char c) {
    if (!is_ascii(c)) refuse("a non-ASCII character outside a string or a comment (TOML allows them only there)");
    if (bare_) {
      if (!ends_bare_value(c)) return In::Code;  // a quote or a brace in `x = 1{"...` is part of the value
      bare_ = false;
    }
    if (c != '\n' && is_whitespace(c)) return In::Code;
    const char before = last_;
    last_ = c;
    switch (c) {
      case '\n':
        if (nest_.empty()) {
          key_side_ = true;
          in_header_ = false;
        }
        return In::Code;
      case '#':
        return In::Comment;
      case '=':
        if (!key_side_) bare_ = true;  // `x = =...`: not TOML; read as toml++ may, on to a terminator
        key_side_ = false;
        return In::Code;
      case '[':
        if (key_side_ && nest_.empty() && (before == '\n' || (before == '[' && in_header_))) {
          in_header_ = true;  // [table] or [[array of tables]]
        } else {
          nest_.push_back('[');
          key_side_ = false;
        }
        return In::Code;
      case '{':
        nest_.push_back('{');
        key_side_ = true;
        return In::Code;
      case ']':
      case '}':
        if (!nest_.empty() && nest_.back() == (c == ']' ? '[' : '{')) nest_.pop_back();
        if (!nest_.empty() || c == '}') key_side_ = false;
        return In::Code;
      case ',':
        key_side_ = !nest_.empty() && nest_.back() == '{';
        return In::Code;
      case '"':
      case '\'': {
        const bool token_start =
            before == '\n' || before == '=' || before == '[' || before == ',' || before == '{' || (before == '.' && key_side_);
        if (!token_start) return In::Code;
        if (c == '"') return opens_triple('"') ? In::MultiBasic : In::Basic;
        return opens_triple('\'') ? In::MultiLiteral : In::Literal;
      }
      default:
        // A number, a boolean, a date: toml++ reads it up to a value terminator, whatever comes before that.
        if (!key_side_) bare_ = true;
        return In::Code;
    }
  }

  // What ends a bare value for toml++ (is_value_terminator): whitespace, ] } , #.
  static bool ends_bare_value(char c) {
    return is_whitespace(c) || c == ']' || c == '}' || c == ',' || c == '#';
  }

  // A string ends at its closing quote (or, unterminated, at a line break).
  In end_of_string(char c) {
    if (c == '\n') return code(c);
    last_ = '"';
    return In::Code;
  }

  // Past s_[i_], keeping the line and the column (in code points, as toml++ counts).
  void step() {
    if (s_[i_] == '\n') {
      ++line_;
      col_ = 1;
    } else if (!is_continuation(s_[i_])) {
      ++col_;
    }
    ++i_;
  }

  // At an opening quote: is it the first of three? Then past the first two.
  bool opens_triple(char q) {
    if (s_.substr(i_, 3) != std::string(3, q)) return false;
    step();
    step();
    return true;
  }

  // In a multi-line string at a quote: three or more close it (up to two more
  // belong to the string), and the scan goes on at the last of them.
  bool closes_triple(char q) {
    if (s_.substr(i_, 3) != std::string(3, q)) return false;
    while (i_ + 1 < s_.size() && s_[i_ + 1] == q) step();
    return true;
  }

  // At a backslash in a multi-line basic string: toml++ tests the character
  // after it, and after a line-ending backslash the first one it does not trim.
  void escape_in_multi_line() {
    step();
    if (i_ >= s_.size()) return;
    if (!is_ascii(s_[i_])) refuse("a non-ASCII character right after a backslash (not an escape TOML knows)");
    if (!is_trimmed(s_[i_])) {
      step();  // an ASCII escape letter: \" \\ \n \uXXXX ...
      return;
    }
    while (i_ < s_.size() && is_trimmed(s_[i_])) step();
    if (i_ < s_.size() && !is_ascii(s_[i_]))
      refuse("a non-ASCII character first after a line-ending backslash: toml++ 3.3 cannot read it there; "
             "write it as a Unicode escape sequence");
  }

  [[noreturn]] void refuse(const char* what) const {
    throw toml::parse_error(what, toml::source_position{line_, col_},
                            std::make_shared<const std::string>(origin_));
  }

  std::string_view s_;
  std::string origin_;
  std::size_t i_ = 0;
  char last_ = '\n';       ///< the last character outside strings that is not whitespace; '\n' at a line start
  bool key_side_ = true;   ///< before the '=' of a key/value (or in a table header)
  bool in_header_ = false;
  bool bare_ = false;      ///< in a bare value (number, boolean, date): up to its terminator
  std::string nest_;       ///< the open arrays '[' and inline tables '{' of the value being read
  toml::source_index line_ = 1;
  toml::source_index col_ = 1;
};

}  // namespace

void check_toml_characters(std::string_view text, std::string_view origin) { Scan(text, origin).run(); }

toml::table parse_toml(std::string_view text, std::string_view origin) {
  check_toml_characters(text, origin);
  return toml::parse(text, origin);
}

}  // namespace lss
