// `lss-emu replay FILE [--speed N | --as-fast-as-possible] [--output FILE]
// [--sniff FILE] [--trace FILE.csv]`: the command line of the replayer (see
// record_replay.hpp, docs/replay.md). The sniffer and the trace are the
// daemon's own (sniffer.hpp, trace.hpp), fed by the replayed buses.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <ctime>
#include <memory>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "emulator/observe/line_writer.hpp"
#include "emulator/observe/record_replay.hpp"
#include "emulator/observe/sniffer.hpp"
#include "emulator/observe/trace.hpp"

namespace lss::observe {

/// A replay runs faster than any disk: its sniffer/trace queues may hold up to
/// 1 GiB rather than drop lines (a lost line makes the replay output incomplete).
constexpr std::size_t kReplayQueueBytes = std::size_t{1} << 30;

namespace {

struct ReplayCommand {
  std::string record;
  double speed = 1.0;
  bool as_fast_as_possible = false;
  std::string output;
  std::string sniff;
  std::string sniff_format = "json";
  std::string trace;
  double trace_rate_hz = 100.0;
};

/// FILE for one bus, FILE.<bus name> for each of several.
std::string per_bus_path(const std::string& path, Replayer& r, std::size_t bus) {
  return r.bus_count() == 1 || path == "-" ? path : path + "." + r.bus(bus).config().name;
}

/// The record's "created" (ISO-8601 UTC, to the second) in µs since the epoch; 0 if unreadable.
std::int64_t created_epoch_us(const std::string& created) {
  std::tm tm{};
  if (!strptime(created.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) return 0;
  return static_cast<std::int64_t>(timegm(&tm)) * 1'000'000;
}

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
  app.add_option("--sniff", cmd.sniff, "write the sniffer's lines of the replayed buses to FILE (- = stderr)");
  app.add_option("--sniff-format", cmd.sniff_format, "json or text")->check(CLI::IsMember({"json", "text"}));
  app.add_option("--trace", cmd.trace, "write the state trace (CSV) of the replayed buses to FILE");
  app.add_option("--trace-rate", cmd.trace_rate_hz, "trace samples per second (default 100)")
      ->check(CLI::PositiveNumber);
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

/// What a replay writes: the raw bytes (--output), the sniffer and the trace, per bus.
class ReplayOutputs {
 public:
  /// Opens them all and attaches them to the replayer's buses; throws std::runtime_error with the
  /// line to print when one cannot be written.
  ReplayOutputs(const ReplayCommand& cmd, Replayer& replayer, std::int64_t wall0_us) {
    for (std::size_t b = 0; b < replayer.bus_count(); ++b) {
      if (!cmd.output.empty()) {
        const std::string path = per_bus_path(cmd.output, replayer, b);
        raw_.push_back(std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc));
        if (!*raw_.back()) throw std::runtime_error("--output " + path + ": cannot write it");
      }
      if (!cmd.sniff.empty()) {
        // The sniffer's wall clock is the record's start plus virtual time, so replays agree line for line.
        sniffers_.push_back(std::make_unique<Sniffer>(replayer.bus(b), [wall0_us](TimeUs t) { return wall0_us + t; }));
        sniff_files_.push_back(std::make_unique<SniffFile>(
            *sniffers_.back(), AsyncLineWriter::open(per_bus_path(cmd.sniff, replayer, b), kReplayQueueBytes),
            cmd.sniff_format == "text" ? SniffFormat::Text : SniffFormat::Json));
      }
      if (!cmd.trace.empty()) {
        auto writer = AsyncLineWriter::open(per_bus_path(cmd.trace, replayer, b), kReplayQueueBytes);
        writer->push(trace_csv_header());
        traces_.push_back(std::make_unique<TraceRecorder>(replayer.bus(b), writer, cmd.trace_rate_hz));
      }
    }
    if (!raw_.empty())
      replayer.on_output([this](std::size_t bus, std::span<const std::uint8_t> bytes, TimeUs) {
        raw_[bus]->write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      });
  }

  /// Flushes everything; returns how many sniffer/trace lines were lost.
  std::uint64_t flush() {
    for (auto& o : raw_) o->flush();
    std::uint64_t lost = 0;
    for (auto& f : sniff_files_) {
      f->flush();
      lost += f->dropped();
    }
    for (auto& t : traces_) {
      t->flush();
      lost += t->dropped();
    }
    return lost;
  }

 private:
  std::vector<std::unique_ptr<std::ofstream>> raw_;
  std::vector<std::unique_ptr<Sniffer>> sniffers_;
  std::vector<std::unique_ptr<SniffFile>> sniff_files_;
  std::vector<std::unique_ptr<TraceRecorder>> traces_;
};

/// "N bytes, crc32 X" of each bus (prefixed by its name when there are several).
std::string output_summary(Replayer& r) {
  std::string summary;
  for (std::size_t b = 0; b < r.bus_count(); ++b) {
    if (!summary.empty()) summary += "; ";
    if (r.bus_count() > 1) summary += r.bus(b).config().name + ": ";
    summary += std::to_string(r.out_bytes(b)) + " bytes, crc32 " + hex8(r.out_crc32(b));
  }
  return summary;
}

}  // namespace

int run_replay_command(int argc, const char* const* argv) {
  ReplayCommand cmd;
  if (auto code = parse(argc, argv, cmd)) return *code;
  Record record;  // the replayer reads it while it runs
  std::unique_ptr<Replayer> replayer;
  std::unique_ptr<ReplayOutputs> outputs;
  try {
    record = read_record(cmd.record);
    replayer = std::make_unique<Replayer>(record);
    outputs = std::make_unique<ReplayOutputs>(cmd, *replayer, created_epoch_us(record.header.created));
  } catch (const RecordError& e) {
    std::cerr << "lss-emu replay: error: " << cmd.record << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lss-emu replay: error: " << (replayer ? "" : cmd.record + ": ") << e.what() << "\n";
    return 2;
  }
  replayer->run({cmd.speed, cmd.as_fast_as_possible});
  if (const std::uint64_t lost = outputs->flush(); lost > 0) {
    std::cout << "replay: " << lost << " sniffer/trace line(s) lost (the disk fell behind): output incomplete" << std::endl;
    return 1;
  }
  if (const auto& d = replayer->divergence()) {
    std::cout << "replay: output differs from the record: " << d->what << std::endl;
    return 1;
  }
  std::cout << "replay: output identical (" << output_summary(*replayer) << ")" << std::endl;
  return 0;
}

}  // namespace lss::observe
