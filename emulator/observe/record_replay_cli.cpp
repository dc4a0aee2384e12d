// `lss-emu replay FILE [--speed N | --as-fast-as-possible] [--output FILE]`:
// the command line of the replayer (see record_replay.hpp, docs/replay.md).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "emulator/observe/record_replay.hpp"

namespace lss::observe {

namespace {

struct ReplayCommand {
  std::string record;
  double speed = 1.0;
  bool as_fast_as_possible = false;
  std::string output;
};

/// Parses argv[2..]; returns an exit code when parsing ends the run (help, error).
std::optional<int> parse(int argc, const char* const* argv, ReplayCommand& cmd) {
  CLI::App app{"Re-runs a record made with --record in virtual time, with no host, and checks that the servo->host "
               "bytes come out exactly as recorded.",
               "lss-emu replay"};
  app.add_option("FILE", cmd.record, "the record (--record FILE of a daemon run)")->required();
  auto* speed = app.add_option("--speed", cmd.speed, "virtual time runs N times as fast as real time (default 1)")
                    ->check(CLI::PositiveNumber);
  app.add_flag("--as-fast-as-possible", cmd.as_fast_as_possible, "do not wait for the wall clock at all")
      ->excludes(speed);
  app.add_option("--output", cmd.output,
                 "write the replayed servo->host bytes, raw, to FILE (several buses: FILE.<bus name>)");
  try {
    app.parse(argc - 1, argv + 1);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "lss-emu replay: error: " << e.what() << "\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace

int run_replay_command(int argc, const char* const* argv) {
  ReplayCommand cmd;
  if (auto code = parse(argc, argv, cmd)) return *code;
  Record record;
  try {
    record = read_record(cmd.record);
  } catch (const RecordError& e) {
    std::cerr << "lss-emu replay: error: " << cmd.record << ": " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<Replayer> replayer;
  try {
    replayer = std::make_unique<Replayer>(record);
  } catch (const std::exception& e) {
    std::cerr << "lss-emu replay: error: " << cmd.record << ": " << e.what() << "\n";
    return 2;
  }
  std::vector<std::unique_ptr<std::ofstream>> outputs;
  if (!cmd.output.empty()) {
    for (std::size_t b = 0; b < replayer->bus_count(); ++b) {
      const std::string path = replayer->bus_count() == 1 ? cmd.output : cmd.output + "." + replayer->bus(b).config().name;
      outputs.push_back(std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc));
      if (!*outputs.back()) {
        std::cerr << "lss-emu replay: error: --output " << path << ": cannot write it\n";
        return 2;
      }
    }
    replayer->on_output([&outputs](std::size_t bus, std::span<const std::uint8_t> bytes, TimeUs) {
      outputs[bus]->write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    });
  }
  replayer->run({cmd.speed, cmd.as_fast_as_possible});
  for (auto& o : outputs) o->flush();
  if (const auto& d = replayer->divergence()) {
    std::cout << "replay: output differs from the record: " << d->what << std::endl;
    return 1;
  }
  std::string summary;
  for (std::size_t b = 0; b < replayer->bus_count(); ++b) {
    if (!summary.empty()) summary += "; ";
    if (replayer->bus_count() > 1) summary += replayer->bus(b).config().name + ": ";
    summary += std::to_string(replayer->out_bytes(b)) + " bytes, crc32 " + hex8(replayer->out_crc32(b));
  }
  std::cout << "replay: output identical (" << summary << ")" << std::endl;
  return 0;
}

}  // namespace lss::observe
