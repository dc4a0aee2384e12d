// The one entry to the TOML library (config files, scenario files, the servo
// model table): toml::parse behind a guard for a bug of toml++ 3.3.0, the
// version Debian 12 ships.
//
// toml++ 3.3.0 asks "is this horizontal whitespace?" of the character after a
// key or value, of every character outside strings, and of the first character
// after a backslash in a multi-line basic string. For code points in
// U+00A1–U+0499, U+2C5E–U+2FFF, U+3001–U+3057 and U+FB26–U+FEFE (its lookup
// table; tests/daemon/toml_text_test.cpp's toml_answer_defined) that test runs into
// __builtin_unreachable(): undefined behaviour (found by fuzz_front_ends,
// where toml++ is compiled from its headers under UBSan; upstream issues
// marzer/tomlplusplus#190 and #295, fixed after 3.3.0). "ambient = 25 °C" is
// enough. So the guard refuses, with a toml::parse_error of its own at the
// character's line and column, a non-ASCII character that toml++ would test:
//  - outside strings and comments, where TOML allows none anyway (bare keys
//    are ASCII in TOML 1.0), so no valid document is refused there. A quote
//    opens a string only first in a key or a value, and nothing is a string
//    or a bracket inside a bare value (`x = 1"...`, `x = 1{"...`): toml++
//    reads such a value on to its terminator, testing each character;
//  - right after a backslash in a multi-line basic string, or as the first
//    character after its line-ending backslash and the whitespace it trims.
//    This is valid TOML; the message says to write the character as an escape.
// Everything else goes to toml::parse unchanged.
#pragma once

#include <string_view>

#include <toml++/toml.h>

namespace lss {

/// toml::parse(text, origin) after the guard above; throws toml::parse_error.
toml::table parse_toml(std::string_view text, std::string_view origin);

/// The guard alone: throws the toml::parse_error parse_toml would, or returns.
void check_toml_characters(std::string_view text, std::string_view origin);

}  // namespace lss
