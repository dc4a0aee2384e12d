// `lss-emu sniff FILE`: JSON lines in, text lines out (sniff_record.hpp).
#include "emulator/observe/sniff_cli.hpp"

#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "emulator/observe/sniff_record.hpp"

namespace lss::observe {

int run_sniff_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  if (argc == 3 && (std::strcmp(argv[2], "-h") == 0 || std::strcmp(argv[2], "--help") == 0)) {
    out << "Usage: lss-emu sniff FILE\n"
           "Prints a sniffer file written with --sniff FILE (JSON lines; '-': stdin) as aligned text lines.\n";
    return 0;
  }
  if (argc != 3) {
    err << "lss-emu: error: usage: lss-emu sniff FILE (a file written with --sniff; '-': stdin)\n";
    return 2;
  }
  const std::string path = argv[2];
  std::ifstream file;
  std::istream* in = &std::cin;
  if (path != "-") {
    file.open(path);
    if (!file) {
      err << "lss-emu: error: sniff FILE = " << path << ": " << std::strerror(errno) << "\n";
      return 2;
    }
    in = &file;
  }
  int status = 0;
  std::size_t number = 0;
  for (std::string line; std::getline(*in, line);) {
    ++number;
    if (line.empty()) continue;
    std::string why;
    if (auto r = parse_json_line(line, &why)) {
      out << to_text_line(*r) << '\n';
    } else {
      err << path << ":" << number << ": not a sniffer line: " << why << "\n";
      status = 1;
    }
  }
  return status;
}

}  // namespace lss::observe
