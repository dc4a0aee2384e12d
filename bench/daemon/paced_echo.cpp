// The baseline of the daemon's real-timing benchmark: an ideal paced echo.
// It opens a pty, prints the slave's path, and answers each "#<id>QD\r" with
// "*<id>QD<VALUE>\r" whose bytes it writes one by one at the times the emulator's
// wire model gives (query bytes at 10 bits/baud from the moment the query was
// read, the firmware latency, then each reply byte when it has finished on the
// wire), sleeping to absolute deadlines in between. It does nothing else, so
// what a client measures against it is the machine's and the client's own
// delay; what it measures against lss-emu beyond that is the emulator's.
// It also records how late each of its own writes was against the modelled
// time (the same figure lss-emu reports in GET /v1/bus real_time) and prints
// "late_us count=N p50=A p90=B p99=C max=D" on stdout when sent SIGTERM.
// With HOLD_US it writes as lss-emu's driver does (DriverLimits::output_hold_us,
// BusDriver::next_wake_us): the bytes finishing within HOLD_US after the first
// unwritten one has finished go out in one write when the last of them has
// finished. (Until 2026-12-24 it slept until HOLD_US after the first and so
// wrote a reply's last byte up to HOLD_US after its time, later than lss-emu,
// and answered 5-10 % fewer round trips a second.)
// VALUE is the reply's value text, "1234" unless given: a comparison with
// lss-emu passes what its servos answer, so that both write as many bytes
// (idle servos answer QD0: "1234" made each reply three bytes longer, 33 us at
// 921600, and the echo answered 8-9 % fewer round trips a second).
//   lss_bench_paced_echo [BAUD [LATENCY_US [HOLD_US [VALUE]]]]   (defaults 115200 150 0 1234)
#include <pty.h>
#include <signal.h>
#include <sys/prctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

volatile sig_atomic_t g_stop = 0;
void on_term(int) { g_stop = 1; }

void print_lateness(std::vector<long long>& late_us) {
  std::sort(late_us.begin(), late_us.end());
  auto at = [&](double q) {
    return late_us.empty() ? 0LL : late_us[static_cast<std::size_t>(q * static_cast<double>(late_us.size() - 1))];
  };
  std::printf("late_us count=%zu p50=%lld p90=%lld p99=%lld max=%lld\n", late_us.size(), at(0.5), at(0.9),
              at(0.99), late_us.empty() ? 0LL : late_us.back());
  std::fflush(stdout);
}

long long now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * 1'000'000'000LL + t.tv_nsec;
}

void sleep_until_ns(long long ns) {
  timespec t{static_cast<time_t>(ns / 1'000'000'000LL), static_cast<long>(ns % 1'000'000'000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

}  // namespace

int main(int argc, char** argv) {
  const long baud = argc > 1 ? std::atol(argv[1]) : 115200;
  const long latency_us = argc > 2 ? std::atol(argv[2]) : 150;
  const long hold_us = argc > 3 ? std::atol(argv[3]) : 0;
  const std::string value = argc > 4 ? argv[4] : "1234";
  if (baud <= 0 || latency_us < 0 || hold_us < 0 || value.find('\r') != std::string::npos) {
    std::fprintf(stderr, "usage: %s [BAUD [LATENCY_US [HOLD_US [VALUE]]]]\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);  // as lss-emu does
  struct sigaction sa{};
  sa.sa_handler = on_term;  // no SA_RESTART: a blocked read() returns EINTR
  sigaction(SIGTERM, &sa, nullptr);
  int master = -1;
  int slave = -1;
  char name[256] = {0};
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    std::fprintf(stderr, "openpty: %s\n", std::strerror(errno));
    return 1;
  }
  termios tio{};
  tcgetattr(slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  std::printf("%s\n", name);
  std::fflush(stdout);

  const long long byte_ns = 10LL * 1'000'000'000LL / baud;
  std::string query;
  long long first_byte_ns = 0;
  char buf[256];
  std::vector<long long> late_us;
  late_us.reserve(1 << 20);
  for (;;) {
    const ssize_t n = read(master, buf, sizeof buf);
    if (g_stop) break;
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    const long long read_ns = now_ns();
    for (ssize_t i = 0; i < n; ++i) {
      if (query.empty()) {
        if (buf[i] != '#') continue;
        first_byte_ns = read_ns;  // the emulator too starts the query's wire time when it reads it
      }
      query += buf[i];
      if (buf[i] != '\r') continue;
      const std::string reply = "*" + query.substr(1, query.size() - 2) + value + "\r";
      const long long start = first_byte_ns + static_cast<long long>(query.size()) * byte_ns + latency_us * 1000LL;
      auto end_of = [&](std::size_t k) { return start + static_cast<long long>(k + 1) * byte_ns; };
      for (std::size_t k = 0; k < reply.size();) {
        // The bytes finishing within the hold after the first unwritten one go
        // out together when the last of them has finished (BusDriver::next_wake_us).
        std::size_t j = k + 1;
        while (j < reply.size() && end_of(j) <= end_of(k) + hold_us * 1000LL) ++j;
        const long long wake = end_of(j - 1);
        sleep_until_ns(wake);
        const long long written = now_ns();
        if (write(master, reply.data() + k, j - k) != static_cast<ssize_t>(j - k)) break;
        for (; k < j; ++k) late_us.push_back(std::max(0LL, (written - end_of(k)) / 1000));
      }
      query.clear();
    }
  }
  print_lateness(late_us);
  return 0;
}
