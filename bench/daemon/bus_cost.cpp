// What lss-emu's own logic costs on top of MuJoCo, without the wall clock:
// the daemon's bus (built from a command line, as lss-emu builds it: the same
// generated model, the same plant behind ThreadedPlant) is advanced in virtual
// time on this thread, event by event as the real-time driver advances it, and
// timed (CLOCK_THREAD_CPUTIME_ID) against a bare mj_step of a copy of its own
// model and data, in alternating rounds in one process, so caches and machine
// noise hit both alike. No sleeping, no wake-ups, no pty: the difference
// between this ratio and the daemon's (bench/daemon/cost_vs.py) is what
// serving real time costs on the machine.
//
//   lss_bench_bus_cost [--rounds N] [--ticks N] [--hold] [--host [--inline]] [-- lss-emu options...]
//
// Idle (default): the booted bus left alone (steps inline, as the daemon's
// quiet bus): every servo limp. --hold: the same after "#254D0" and a second
// of settling, so every servo holds its position (the control law runs).
// --host: a host at the bus's baud (921600 unless lss-emu options are given)
// sends #<id>QD to every configured ID in turn, each as soon as the previous
// reply's last byte is out (the cost_vs.py --host loop, in virtual time); the
// plant steps on its worker, as the daemon's does while a host talks, and the
// ratio counts this thread's CPU plus the worker's step (the process's CPU);
// with --inline the steps stay on this thread (the protocol's cost without the
// hand-off).
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/setup/bus_setup.hpp"
#include "emulator/setup/options.hpp"
#include "emulator/physics/physics.hpp"
#include "emulator/physics/threaded_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;

namespace {

double cpu_us(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 7, ticks = 500;
  bool host = false, steps_inline = false, hold = false;
  std::vector<const char*> emu_args = {"lss-emu", "--servos", "0-250", "--baud", "921600"};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--rounds") == 0 && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--ticks") == 0 && i + 1 < argc) {
      ticks = std::max(10, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--hold") == 0) {
      hold = true;
    } else if (std::strcmp(argv[i], "--host") == 0) {
      host = true;
    } else if (std::strcmp(argv[i], "--inline") == 0) {
      steps_inline = true;
    } else if (std::strcmp(argv[i], "--") == 0) {
      emu_args.resize(1);
      emu_args.insert(emu_args.end(), argv + i + 1, argv + argc);
      break;
    } else {
      std::fprintf(stderr, "usage: %s [--rounds N] [--ticks N] [--hold] [--host [--inline]] [-- lss-emu options...]\n", argv[0]);
      return 2;
    }
  }
  emu_args.push_back("--pty");  // never opened: parse_command_line wants an endpoint
  emu_args.push_back("/tmp/lss-bench-bus-cost.unused");
  daemon::CommandLine cl = daemon::parse_command_line(static_cast<int>(emu_args.size()), emu_args.data());
  if (cl.exit_code) return *cl.exit_code;
  const daemon::Options& opts = cl.options;
  const daemon::BusOptions& bo = opts.buses.front();

  servo::MemoryEepromStore store;
  auto plant = daemon::make_plant(opts, bo);
  auto* threaded = dynamic_cast<physics::ThreadedPlant*>(plant.get());
  if (threaded == nullptr) {
    std::fprintf(stderr, "lss_bench_bus_cost: needs the MuJoCo plant (not --physics kinematic)\n");
    return 2;
  }
  threaded->set_inline(!host || steps_inline);
  auto bus = daemon::make_bus(opts, bo, std::move(plant), store);
  bool got_reply = false;
  bus->set_output_sink([&](std::span<const std::uint8_t> bytes, TimeUs) {
    for (auto c : bytes)
      if (c == '\r') got_reply = true;
  });

  TimeUs now = bus->config().boot_delay_us + 200'000;  // booted, settled
  bus->advance_to(now);
  if (hold) {  // every servo to 0 degrees, then a second to get there and settle
    const std::string q = "#254D0\r";
    bus->host_write(std::span(reinterpret_cast<const std::uint8_t*>(q.data()), q.size()), now, bo.baud);
    now += 1'000'000;
    bus->advance_to(now);
  }
  threaded->wait_idle();
  auto& mj = dynamic_cast<physics::MujocoPlant&>(threaded->inner());
  mjModel* m = mj_copyModel(nullptr, &mj.model());
  mjData* d = mj_makeData(m);
  mj_copyData(d, m, &mj.data());

  const clockid_t clock = host ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID;
  const TimeUs period = bus->plant().period_us();
  std::vector<double> emu_us, bare_us, ratio;
  std::uint64_t trips = 0;
  std::size_t next_slot = 0;  // the host asks every configured ID in turn, at the bus's baud
  for (int r = 0; r < rounds + 1; ++r) {  // round 0 warms up
    const std::uint64_t ticks0 = bus->counters().physics_ticks;
    const TimeUs end = now + ticks * period;
    const double c0 = cpu_us(clock);
    if (host) {
      while (now < end) {
        const std::string q = "#" + std::to_string(bo.servos[next_slot].id) + "QD\r";
        next_slot = (next_slot + 1) % bo.servos.size();
        got_reply = false;
        bus->host_write(std::span(reinterpret_cast<const std::uint8_t*>(q.data()), q.size()), now, bo.baud);
        // A round ends after a reply, never inside one: a reply left in flight would end the
        // next round's first trip early and leave two queries in flight from then on.
        while (!got_reply && now < end + 100'000) {
          now = bus->next_event_us();
          bus->advance_to(now);
        }
        trips += got_reply && r > 0;
      }
    } else {
      while (now < end) {
        now = bus->next_event_us();
        bus->advance_to(now);
      }
    }
    threaded->wait_idle();
    const double c1 = cpu_us(clock);
    const auto steps = static_cast<int>(bus->counters().physics_ticks - ticks0);
    for (int k = 0; k < steps; ++k) mj_step(m, d);
    const double c2 = cpu_us(clock);
    if (r == 0) continue;
    emu_us.push_back((c1 - c0) / steps);
    bare_us.push_back((c2 - c1) / steps);
    ratio.push_back(emu_us.back() / bare_us.back());
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  const std::string what = !host ? (hold ? "holding" : "idle")
                                 : "full-speed host at " + std::to_string(bo.baud) + (steps_inline ? ", steps inline" : "");
  std::printf("bus cost (%s, %zu servos, in virtual time): %.2f us per physics tick, bare mj_step %.2f us, "
              "ratio %.3f (median of %d rounds of %d ticks; rounds:",
              what.c_str(), bo.servos.size(), median(emu_us), median(bare_us), median(ratio), rounds, ticks);
  for (double q : ratio) std::printf(" %.3f", q);
  std::printf(")");
  if (host)
    std::printf("; %.0f round trips per virtual second",
                static_cast<double>(trips) * 1e6 / static_cast<double>(rounds * ticks * period));
  std::printf("\n");
  return 0;
}
