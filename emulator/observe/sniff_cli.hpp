// `lss-emu sniff FILE`: prints a sniffer JSON-lines file as aligned text lines.
#pragma once

#include <iosfwd>

namespace lss::observe {

/// argv[1] is "sniff". Reads FILE ("-": stdin), writes text lines to `out`,
/// problems to `err`. Returns 0; 1 when some line was not a sniffer line
/// (reported with its line number, the rest still printed); 2 on bad usage or
/// an unreadable file.
int run_sniff_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace lss::observe
