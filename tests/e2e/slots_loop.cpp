// A host driving lss-emu through its pty as Lynxmotion's ROS 2 bus plugin does
// with broadcast slots (LSS-ROS2-Control on AlternativeLSS's
// feature/lss-bus-refactor; its bytes are described in docs/protocol-notes.md
// "Broadcast slots"; this program is the project's own, written from those
// bytes): the activation broadcasts, each joint's LED, the slot configuration,
// then every period the broadcast state request `#254QD0QC0QS\r` followed by
// one line of D moves, for the hexapod's 18 servos (IDs 11-13 ... 61-63) at
// 921600 baud.
//
//   lss_slots_loop --lss-emu PATH                 e2e (ctest e2e_broadcast_slots): 600 periods at 60 Hz;
//                                                 every period's 54 replies complete and in slot order,
//                                                 QD follows the commanded D; exit 1 otherwise
//   lss_slots_loop --lss-emu PATH --bench N       N periods as fast as the bus allows: request, wait
//                                                 for the 54th reply, moves line, next; prints the rate
//   --periods N, --rate HZ                        the e2e loop's length and rate
//   -- ARGS...                                    more lss-emu options (e.g. --sniff FILE --sniff-format text)
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace {

// ---------------------------------------------------------------- clock

double now_s() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

void sleep_until(double t_s) {
  timespec t{static_cast<time_t>(t_s), static_cast<long>((t_s - std::floor(t_s)) * 1e9)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "lss_slots_loop: %s\n", what.c_str());
  std::exit(1);
}

// ---------------------------------------------------------------- the daemon

/// lss-emu in a temporary directory, its READY line read; SIGTERM at the end.
class Daemon {
 public:
  Daemon(const std::string& binary, const std::string& servos, int baud, const std::vector<std::string>& extra) {
    char tmpl[] = "/tmp/lss-slots-XXXXXX";
    if (mkdtemp(tmpl) == nullptr) die("mkdtemp failed");
    dir_ = tmpl;
    int out[2];
    if (pipe(out) != 0) die("pipe failed");
    const std::string state = dir_ + "/state", pty = dir_ + "/ttyLSS0", log = dir_ + "/stderr.log";
    const std::string baud_s = std::to_string(baud);
    pid_ = fork();
    if (pid_ < 0) die("fork failed");
    if (pid_ == 0) {
      dup2(out[1], 1);
      const int err = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) dup2(err, 2);
      close(out[0]);
      std::vector<std::string> args = {binary, "--state-dir", state, "--pty", pty, "--boot-delay", "0.3",
                                       "--servos", servos, "--baud", baud_s};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    std::string line;
    const double deadline = now_s() + 30.0;
    char c = 0;
    while (line.empty() || line.back() != '\n') {
      if (now_s() > deadline) die("no READY line within 30 s");
      const ssize_t n = read(out[0], &c, 1);
      if (n <= 0) die("lss-emu exited before READY (" + log + ")");
      line += c;
    }
    out_ = out[0];
    const std::string key = "\"pty\": \"";
    const auto at = line.find(key);
    if (line.rfind("READY ", 0) != 0 || at == std::string::npos) die("unexpected first line: " + line);
    pty_ = line.substr(at + key.size(), line.find('"', at + key.size()) - at - key.size());
  }
  ~Daemon() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (out_ >= 0) close(out_);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  const std::string& pty() const { return pty_; }

 private:
  std::string dir_, pty_;
  pid_t pid_ = -1;
  int out_ = -1;
};

// ---------------------------------------------------------------- the port

/// The pty opened as the plugin's POSIX channel opens a serial port: non-blocking, raw 8N1 at the baud.
class Port {
 public:
  Port(const std::string& path, speed_t speed) {
    fd_ = open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) die("cannot open " + path + ": " + std::strerror(errno));
    termios tio{};
    tcgetattr(fd_, &tio);
    cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    cfsetspeed(&tio, speed);
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    tcflush(fd_, TCIFLUSH);
    if (tcsetattr(fd_, TCSANOW, &tio) != 0) die("tcsetattr failed");
  }
  ~Port() { close(fd_); }
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  void write_all(const std::string& s) {
    std::size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = ::write(fd_, s.data() + done, s.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
        die(std::string("write: ") + std::strerror(errno));
      } else {
        usleep(100);  // the host line is full (the daemon paces it at the baud)
      }
    }
  }
  /// Whatever has arrived (nothing blocks).
  std::string read_available() {
    std::string out;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  int fd_ = -1;
};

// ---------------------------------------------------------------- the robot

struct Joint {
  int id;
  int amplitude_ddeg;  ///< of its sine move
};

std::vector<Joint> hexapod_joints() {
  std::vector<Joint> j;
  for (int leg = 1; leg <= 6; ++leg)
    for (int k = 1; k <= 3; ++k) j.push_back({leg * 10 + k, 100 + 50 * k});
  return j;
}

constexpr double kMoveHz = 0.4;  ///< the sine every joint follows (peak speed 2*pi*0.4*25 deg = 63 deg/s < SD700)

int commanded_ddeg(const Joint& j, double t_s) {
  return static_cast<int>(std::lround(j.amplitude_ddeg * std::sin(2.0 * M_PI * kMoveHz * t_s)));
}

/// The line of moves for every joint, as the plugin writes it: `#11D<v>#12D<v>...#63D<v>\r`.
std::string moves_line(const std::vector<Joint>& joints, double t_s, std::vector<int>* values) {
  std::string s;
  values->clear();
  for (const Joint& j : joints) {
    const int v = commanded_ddeg(j, t_s);
    values->push_back(v);
    s += "#" + std::to_string(j.id) + "D" + std::to_string(v);
  }
  return s + "\r";
}

constexpr const char* kStateRequest = "#254QD0QC0QS\r";
constexpr std::array<const char*, 3> kStateLetters = {"QD", "QC", "QS"};

/// Replies split at '\r' as they arrive; checked against the expected sequence
/// (per period: for each joint in slot order, QD, QC, QS).
class ReplyStream {
 public:
  explicit ReplyStream(const std::vector<Joint>& joints) : joints_(joints) {}

  void feed(const std::string& bytes) {
    for (char c : bytes) {
      if (c != '\r') {
        if (partial_.size() < 64) partial_ += c;
        continue;
      }
      reply_bytes_ += partial_.size() + 1;
      check(partial_);
      partial_.clear();
    }
  }
  std::size_t per_period() const { return joints_.size() * kStateLetters.size(); }
  std::size_t received() const { return received_; }
  std::size_t errors() const { return errors_; }
  /// Bytes of every complete reply so far, '\r' included.
  std::size_t reply_bytes() const { return reply_bytes_; }
  /// QD of joint j in period p (valid once received).
  int qd(std::size_t p, std::size_t j) const { return qd_[p * joints_.size() + j]; }

 private:
  void check(const std::string& r) {
    const std::size_t n = received_++;
    const std::size_t j = (n % per_period()) / kStateLetters.size();
    const char* letters = kStateLetters[n % kStateLetters.size()];
    const std::string prefix = "*" + std::to_string(joints_[j].id) + letters;
    char* end = nullptr;
    const long v = r.rfind(prefix, 0) == 0 ? std::strtol(r.c_str() + prefix.size(), &end, 10) : 0;
    if (end == nullptr || *end != '\0' || end == r.c_str() + prefix.size()) {
      if (errors_++ < 5)
        std::fprintf(stderr, "reply %zu (period %zu): expected %s<value>, got \"%s\"\n", n, n / per_period(),
                     prefix.c_str(), r.c_str());
      return;
    }
    if (letters[1] == 'D') {
      if (qd_.size() <= n / kStateLetters.size()) qd_.resize(n / kStateLetters.size() + 1);
      qd_[n / kStateLetters.size()] = static_cast<int>(v);
    }
  }

  const std::vector<Joint>& joints_;
  std::string partial_;
  std::size_t received_ = 0;
  std::size_t errors_ = 0;
  std::size_t reply_bytes_ = 0;
  std::vector<int> qd_;
};

/// Waits until the stream has `count` replies (or the timeout).
bool wait_for(Port& port, ReplyStream& stream, std::size_t count, double timeout_s) {
  const double deadline = now_s() + timeout_s;
  while (stream.received() < count) {
    stream.feed(port.read_available());
    if (stream.received() >= count) break;
    if (now_s() > deadline) return false;
    usleep(50);
  }
  return true;
}

/// What the plugin writes at activation (on_activate), then a check of the slots it gave.
void activate(Port& port, const std::vector<Joint>& joints) {
  port.write_all("#254EM0FPC3LED1AS-3AH-3SD700\r");
  for (const Joint& j : joints) port.write_all("#" + std::to_string(j.id) + "LED3\r");
  std::string slots = "#254SLOTCOUNT" + std::to_string(joints.size());
  for (std::size_t k = 0; k < joints.size(); ++k)
    slots += "#" + std::to_string(joints[k].id) + "SLOT" + std::to_string(k);
  port.write_all(slots + "\r");
  // Not the plugin's: read the slots back, every servo in slot order.
  port.write_all("#254QSLOT\r");
  std::string got, want;
  for (std::size_t k = 0; k < joints.size(); ++k) want += "*" + std::to_string(joints[k].id) + "QSLOT" + std::to_string(k) + "\r";
  const double deadline = now_s() + 2.0;
  while (got.size() < want.size() && now_s() < deadline) {
    got += port.read_available();
    usleep(1000);
  }
  if (got != want) die("QSLOT read-back: expected \"" + want + "\", got \"" + got + "\"");
}

void wait_for_boot(Port& port) {
  const double deadline = now_s() + 10.0;
  while (now_s() < deadline) {
    port.write_all("#63QID\r");
    usleep(20'000);
    if (port.read_available().find("*63QID63\r") != std::string::npos) {
      usleep(20'000);
      port.read_available();
      return;
    }
  }
  die("the servos did not answer within 10 s");
}

int run_e2e(Port& port, const std::vector<Joint>& joints, int periods, double rate_hz) {
  ReplyStream stream(joints);
  std::vector<std::vector<int>> commanded(static_cast<std::size_t>(periods));
  std::size_t on_time = 0;  // periods whose 54 replies were all in when the next period began (the plugin's read)
  const double period_s = 1.0 / rate_hz;
  const double t0 = now_s() + 0.05;
  double worst_late_s = 0.0, prev_send = 0.0;
  int shifted = 0;
  for (int k = 0; k < periods; ++k) {
    // A period this program began late (a loaded machine) must not make the next request
    // overtake the answers to this one: the next waits at least 3/4 of a period (12.5 ms at
    // 60 Hz; the answers take about 8 ms). A real-time controller keeps its periods as well.
    const double nominal = t0 + k * period_s;
    const double at = std::max(nominal, prev_send + 0.75 * period_s);
    shifted += at > nominal;
    sleep_until(at);
    prev_send = now_s();
    worst_late_s = std::max(worst_late_s, prev_send - at);
    stream.feed(port.read_available());
    if (k > 0 && stream.received() >= static_cast<std::size_t>(k) * stream.per_period()) ++on_time;
    port.write_all(kStateRequest);
    port.write_all(moves_line(joints, k * period_s, &commanded[static_cast<std::size_t>(k)]));
  }
  const std::size_t total = static_cast<std::size_t>(periods) * stream.per_period();
  const bool all_in = wait_for(port, stream, total, 1.0);
  if (stream.received() >= total) ++on_time;  // the last period, read after the loop
  // QD sampled at period k's request follows the moves up to period k-1's line.
  double sum_err = 0.0, max_err = 0.0;
  std::size_t samples = 0;
  const int settle = static_cast<int>(rate_hz / 2);  // the first half second: the servos start from rest
  for (int k = std::max(1, settle); k < periods && all_in; ++k) {
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const double e = std::abs(stream.qd(static_cast<std::size_t>(k), j) - commanded[static_cast<std::size_t>(k - 1)][j]);
      sum_err += e;
      max_err = std::max(max_err, e);
      ++samples;
    }
  }
  const double mean_err = samples ? sum_err / static_cast<double>(samples) : 0.0;
  // At rest after the loop, every joint holds its last commanded position.
  usleep(600'000);
  port.read_available();
  ReplyStream final_read(joints);
  port.write_all(kStateRequest);
  const bool final_in = wait_for(port, final_read, final_read.per_period(), 1.0);
  double final_err = 0.0;
  for (std::size_t j = 0; j < joints.size() && final_in; ++j)
    final_err = std::max(final_err, std::abs(double(final_read.qd(0, j) - commanded.back()[j])));

  std::printf("lss_slots_loop: %d periods at %.0f Hz, %zu/%zu replies, %zu out of order or malformed, "
              "%zu/%d periods complete by the next period's read, host wake-up late by up to %.1f ms "
              "(%d periods shifted); |QD - D| mean %.1f max %.1f (0.1 deg), at rest %.1f\n",
              periods, rate_hz, stream.received(), total, stream.errors(), on_time, periods, worst_late_s * 1e3,
              shifted, mean_err, max_err, final_err);
  bool ok = true;
  const auto fail = [&](const char* why) {
    std::fprintf(stderr, "FAIL: %s\n", why);
    ok = false;
  };
  if (!all_in || stream.received() != total) fail("not every period's 54 replies arrived");
  if (stream.errors() != 0) fail("replies out of slot order or malformed");
  // The plugin reads a period's replies at the next period. The answers take about 8 ms of the
  // 16.7 ms, but on a loaded machine a late wake-up of the daemon or of this program pushes some
  // past the next read (they are still complete and in order, checked above); the exact timing is
  // the transcripts' (virtual time). Half of the periods on time catches a layout that is too slow.
  if (on_time * 2 < static_cast<std::size_t>(periods)) fail("fewer than half of the periods complete by the next read");
  if (mean_err > 30.0) fail("QD does not follow D (mean error above 3 degrees)");
  if (max_err > 150.0) fail("QD does not follow D (an error above 15 degrees)");
  if (!final_in || final_err > 20.0) fail("at rest a joint is more than 2 degrees from its last target");
  return ok ? 0 : 1;
}

int run_bench(Port& port, const std::vector<Joint>& joints, int periods) {
  ReplyStream stream(joints);
  std::vector<int> values;
  std::vector<double> lengths;
  std::size_t host_bytes = 0;
  const double start = now_s();
  double prev = start;
  for (int k = 0; k < periods; ++k) {
    port.write_all(kStateRequest);
    if (!wait_for(port, stream, static_cast<std::size_t>(k + 1) * stream.per_period(), 1.0))
      die("period " + std::to_string(k) + ": the 54th reply did not come within 1 s");
    const std::string moves = moves_line(joints, now_s() - start, &values);
    port.write_all(moves);
    host_bytes += std::strlen(kStateRequest) + moves.size();
    const double t = now_s();
    lengths.push_back(t - prev);
    prev = t;
  }
  const double elapsed = now_s() - start;
  std::sort(lengths.begin(), lengths.end());
  const auto q = [&](double f) { return lengths[static_cast<std::size_t>(f * static_cast<double>(lengths.size() - 1))] * 1e3; };
  // The wire model's own period: the moves line and the next request on the host line (10 bits a
  // byte), then for each of the 18 slots the 150 us latency and its three replies.
  const double byte_ms = 10.0 / 921600.0 * 1e3;
  const double ideal_ms = (static_cast<double>(host_bytes + stream.reply_bytes()) * byte_ms) / periods +
                          static_cast<double>(joints.size()) * 0.150;
  std::printf("lss_slots_loop --bench: %d periods in %.2f s: %.1f Hz; period p50 %.2f ms p90 %.2f ms p99 %.2f ms max %.2f ms; "
              "the wire model's period %.2f ms (%.1f Hz), p50 / model %.3f; %zu out of order or malformed\n",
              periods, elapsed, periods / elapsed, q(0.5), q(0.9), q(0.99), lengths.back() * 1e3, ideal_ms,
              1e3 / ideal_ms, q(0.5) / ideal_ms, stream.errors());
  return stream.errors() == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string binary;
  int bench = 0, periods = 600;
  double rate = 60.0;
  std::vector<std::string> extra;  // after `--`: more lss-emu options (--sniff FILE ...)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) die(a + " needs a value");
      return argv[++i];
    };
    if (a == "--lss-emu") binary = next();
    else if (a == "--bench") bench = std::atoi(next().c_str());
    else if (a == "--periods") periods = std::atoi(next().c_str());
    else if (a == "--rate") rate = std::atof(next().c_str());
    else if (a == "--") {
      extra.assign(argv + i + 1, argv + argc);
      break;
    } else die("unknown argument " + a + " (--lss-emu PATH [--bench N] [--periods N] [--rate HZ] [-- DAEMON ARGS])");
  }
  if (binary.empty()) die("--lss-emu PATH is required");
  if (periods <= 0 || rate <= 0.0 || bench < 0) die("--periods, --rate and --bench must be positive");
  const std::vector<Joint> joints = hexapod_joints();
  Daemon daemon(binary, "11-13,21-23,31-33,41-43,51-53,61-63", 921600, extra);
  Port port(daemon.pty(), B921600);
  wait_for_boot(port);
  activate(port, joints);
  const double t = now_s();
  const int rc = bench > 0 ? run_bench(port, joints, bench) : run_e2e(port, joints, periods, rate);
  std::printf("lss_slots_loop: wall %.2f s for the loop\n", now_s() - t);
  return rc;
}
