// CPU cost of the sniffer and the trace on the busiest bus, in virtual time:
// 251 servos at 921600 baud (KinematicPlant, so the figure is the bus and the
// observers, not MuJoCo), a host that sends #<id>QD for every ID in turn, each
// as soon as the previous reply's last byte arrived, for 10 virtual seconds.
// Prints CPU seconds (process: the bus thread and the writer thread) per
// virtual second for: nothing enabled, --sniff (JSON to a file), --sniff text,
// --sniff + --trace 100 Hz. Below 1.0 means that much of a core keeps real time.
//   build/bench/observe/lss_bench_sniff_cost [DIR]   (DIR: where the files go, default /tmp)
#include <time.h>

#include <cstdio>
#include <memory>
#include <string>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/observe/sniffer.hpp"
#include "emulator/observe/trace.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;

namespace {

double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct Result {
  double cpu_per_virtual_s;
  std::uint64_t round_trips;
};

enum class Mode { None, SniffJson, SniffText, SniffAndTrace };

Result run(Mode mode, const std::string& dir) {
  bus::BusConfig cfg;
  cfg.baud = 921600;
  for (int id = 0; id <= 250; ++id) cfg.servos.push_back({static_cast<std::uint8_t>(id), "LSS-ST1", 0});
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, 0);
  bool got_reply = false;
  b.set_output_sink([&](std::span<const std::uint8_t> bytes, TimeUs) {
    for (auto c : bytes)
      if (c == '\r') got_reply = true;
  });
  observe::Sniffer sniffer(b, [](TimeUs t) { return 1'797'292'190'000'000 + t; });
  std::unique_ptr<observe::SniffFile> sniff;
  std::unique_ptr<observe::TraceRecorder> trace;
  if (mode != Mode::None)
    sniff = std::make_unique<observe::SniffFile>(sniffer, observe::AsyncLineWriter::open(dir + "/lss-bench-sniff.jsonl"),
                                                 mode == Mode::SniffText ? observe::SniffFormat::Text
                                                                         : observe::SniffFormat::Json);
  if (mode == Mode::SniffAndTrace) {
    auto w = observe::AsyncLineWriter::open(dir + "/lss-bench-trace.csv");
    w->push(observe::trace_csv_header());
    trace = std::make_unique<observe::TraceRecorder>(b, w, 100.0);
  }
  TimeUs now = 1'300'000;  // booted
  b.advance_to(now);
  const TimeUs end = now + 10'000'000;
  std::uint64_t trips = 0;
  const double c0 = cpu_s();
  for (int id = 0; now < end; id = (id + 1) % 251) {
    const std::string q = "#" + std::to_string(id) + "QD\r";
    got_reply = false;
    b.host_write(std::span(reinterpret_cast<const std::uint8_t*>(q.data()), q.size()), now, 921600);
    while (!got_reply && now < end) {
      now = b.next_event_us();
      b.advance_to(now);
    }
    ++trips;
  }
  if (sniff) sniff->flush();
  if (trace) trace->flush();
  const double c1 = cpu_s();
  return {(c1 - c0) / 10.0, trips};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "/tmp";
  const struct {
    const char* name;
    Mode mode;
  } modes[] = {{"nothing enabled", Mode::None},
               {"--sniff (json)", Mode::SniffJson},
               {"--sniff --sniff-format text", Mode::SniffText},
               {"--sniff + --trace 100 Hz", Mode::SniffAndTrace}};
  for (const auto& m : modes) {
    const Result r = run(m.mode, dir);
    std::printf("sniff cost: %-28s %.3f CPU s per virtual s (%llu round trips in 10 virtual s)\n", m.name,
                r.cpu_per_virtual_s, static_cast<unsigned long long>(r.round_trips));
  }
  std::remove((dir + "/lss-bench-sniff.jsonl").c_str());
  std::remove((dir + "/lss-bench-trace.csv").c_str());
  return 0;
}
