// The command table rendered as Markdown, for `lss-emu --list-commands` and the README.
// Pure: standard library only.
#pragma once

#include <string>

namespace lss::protocol {

/// The command and modifier tables as Markdown (letters, kind, value/range,
/// units, modifiers, session effect, summary), then the parameter table (key,
/// range, rule, factory value, letters, units), generated from the rows.
std::string command_table_markdown();

}  // namespace lss::protocol
